// The process executors' report codec: a robot that stopped before its first update (its local
// gradnorm still +inf) is a valid report; a non-finite value anywhere else is refused.
#include "engine/robot_report_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace asapp {
namespace {

TEST(RobotReportCodec, AnUnknownLocalGradnormRoundTrips) {
  RobotReport r;
  r.updates = 7;
  r.final_local_gradnorm = std::numeric_limits<double>::infinity();
  r.ready_time = 0.5;
  const std::vector<double> wire = EncodeRobotReport(r);
  ASSERT_EQ(wire.size(), RobotReportSize());
  RobotReport back;
  std::string why;
  ASSERT_TRUE(DecodeRobotReport(wire.data(), wire.size(), &back, &why)) << why;
  EXPECT_TRUE(std::isinf(back.final_local_gradnorm));
  EXPECT_EQ(back.updates, 7u);
  ASSERT_TRUE(back.ready_time.has_value());
  EXPECT_EQ(*back.ready_time, 0.5);

  r.final_local_gradnorm = 2.5e-4;
  const std::vector<double> known = EncodeRobotReport(r);
  ASSERT_TRUE(DecodeRobotReport(known.data(), known.size(), &back, &why)) << why;
  EXPECT_EQ(back.final_local_gradnorm, 2.5e-4);
}

TEST(RobotReportCodec, ANonFiniteValueIsRefused) {
  RobotReport r;
  r.seconds_factorize = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> wire = EncodeRobotReport(r);
  RobotReport back;
  std::string why;
  EXPECT_FALSE(DecodeRobotReport(wire.data(), wire.size(), &back, &why));
  EXPECT_NE(why.find("non-finite"), std::string::npos) << why;
}

}  // namespace
}  // namespace asapp
