// What a hostile or broken peer on the LCM bus can and cannot do (memq://, one process): with a
// team key only messages tagged under it get through (no tag, a wrong key, a flipped byte: all
// dropped and counted); with or without a key, no single datagram locks a robot out (a boot in
// the future, an unconfirmed restart, a sequence jump beyond the bounds). docs/SECURITY.md.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include "asapp/transport/lcm_transport.h"
#include "lcm_auth.h"
#include "lcm_test_util.h"
#include "lcm_wire.h"

namespace asapp {
namespace {

using testing::Encode;
using testing::Inbox;

LcmTransportOptions Endpoint(int robot, std::vector<std::uint8_t> key = {}) {
  LcmTransportOptions o;
  o.url = "memq://";
  o.team = "sec";
  o.robot = robot;
  o.num_robots = 3;
  o.d = 2;
  o.r = 3;
  o.neighbours = {robot == 0 ? 1 : 0};
  o.receive_thread = false;
  o.min_publish_interval = 0.0;
  o.team_key = std::move(key);
  return o;
}

std::vector<std::uint8_t> Key(char c) { return std::vector<std::uint8_t>(32, static_cast<std::uint8_t>(c)); }

SeparatorMessage Separators(int robot, std::uint64_t sequence, double fill) {
  SeparatorMessage m;
  m.robot = robot;
  m.sequence = sequence;
  m.d = 2;
  m.r = 3;
  m.poses = {static_cast<std::uint64_t>(100 * robot)};
  m.values = Matrix::Constant(3, 3, fill);
  return m;
}

std::uint64_t NowBoot() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

TEST(LcmSecurity, AKeyedTeamTakesOnlyMessagesTaggedWithItsKey) {
  lcm::LCM bus("memq://");
  std::string error;
  auto a = LcmTransport::CreateShared(Endpoint(0, Key('k')), &bus, &error);
  auto b = LcmTransport::CreateShared(Endpoint(1, Key('k')), &bus, &error);
  ASSERT_TRUE(a && b) << error;
  a->PublishSeparators(Separators(0, 1, 0.5));
  Inbox in;
  b->Poll(in);
  ASSERT_EQ(in.separators.size(), 1u) << "a keyed peer's message must get through";
  EXPECT_EQ(in.separators[0].values(0, 0), 0.5);

  const std::string channel = LcmSeparatorChannel("sec", 0);
  const auto wire = lcm_wire::EncodeSeparators(Separators(0, 2, 9.0), 3, a->boot(), 10).front();
  std::vector<std::uint8_t> plain = Encode(wire);  // 1. no tag at all (an unkeyed forger)
  bus.publish(channel, plain.data(), static_cast<unsigned>(plain.size()));
  std::vector<std::uint8_t> other = plain;  // 2. tagged under another key
  lcm_auth::Seal(Key('x'), channel, &other);
  bus.publish(channel, other.data(), static_cast<unsigned>(other.size()));
  std::vector<std::uint8_t> flipped = plain;  // 3. the right key, one payload byte changed after
  lcm_auth::Seal(Key('k'), channel, &flipped);
  flipped[40] ^= 0x01;
  bus.publish(channel, flipped.data(), static_cast<unsigned>(flipped.size()));
  std::vector<std::uint8_t> moved = plain;  // 4. the right key on another channel's message
  lcm_auth::Seal(Key('k'), LcmSeparatorChannel("sec", 2), &moved);
  bus.publish(channel, moved.data(), static_cast<unsigned>(moved.size()));
  Inbox forged;
  b->Poll(forged);
  EXPECT_TRUE(forged.separators.empty()) << "an unauthenticated message got through";
  EXPECT_EQ(b->counters().unauthenticated, 4u);
  std::vector<std::uint8_t> good = plain;  // the same bytes, tagged right: taken
  lcm_auth::Seal(Key('k'), channel, &good);
  bus.publish(channel, good.data(), static_cast<unsigned>(good.size()));
  b->Poll(forged);
  ASSERT_EQ(forged.separators.size(), 1u);
  EXPECT_EQ(forged.separators[0].values(0, 0), 9.0);
}

TEST(LcmSecurity, UnkeyedAndKeyedEndpointsDoNotTalk) {
  lcm::LCM bus("memq://");
  std::string error;
  auto keyed = LcmTransport::CreateShared(Endpoint(0, Key('k')), &bus, &error);
  auto plain = LcmTransport::CreateShared(Endpoint(1), &bus, &error);
  ASSERT_TRUE(keyed && plain) << error;
  keyed->PublishSeparators(Separators(0, 1, 0.5));
  plain->PublishSeparators(Separators(1, 1, 0.5));
  Inbox a, b;
  keyed->Poll(a);
  plain->Poll(b);
  EXPECT_TRUE(a.separators.empty());
  EXPECT_TRUE(b.separators.empty());
  EXPECT_EQ(keyed->counters().unauthenticated, 1u);
  EXPECT_EQ(plain->counters().malformed, 1u) << "the tag breaks the layout for an unkeyed reader";
}

TEST(LcmSecurity, ShortKeysAreRefused) {
  LcmTransportOptions o = Endpoint(0, std::vector<std::uint8_t>(8, 1));
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("16 bytes"), std::string::npos) << why;
}

// Without a key: one forged status with a huge boot, or separators with a huge sequence, used to
// make every later real message of that robot stale for the rest of the run.
TEST(LcmSecurity, NoSingleDatagramLocksARobotOut) {
  lcm::LCM bus("memq://");
  std::string error;
  auto b = LcmTransport::CreateShared(Endpoint(1), &bus, &error);
  ASSERT_TRUE(b) << error;
  const std::string channel = LcmSeparatorChannel("sec", 0);
  const std::uint64_t boot = NowBoot();
  auto send = [&](std::uint64_t wire_boot, std::uint64_t seq, double fill) {
    bus.publish(channel, &lcm_wire::EncodeSeparators(Separators(0, seq, fill), 3, wire_boot, 10).front());
  };
  send(boot, 1, 1.0);
  Inbox in;
  b->Poll(in);
  ASSERT_EQ(in.separators.size(), 1u);
  send(boot + 3600ull * 1000000ull * 24 * 365, 1, 66.0);  // a boot a year ahead: refused outright
  send(boot + 1000, 1, 77.0);                              // a plausible restart, but alone
  send(boot, 1ull << 60, 88.0);                            // a sequence no real robot reaches
  send(boot, 2000000, 99.0);                               // a jump far beyond the elapsed time
  StatusMessage forged;
  forged.robot = 0;
  forged.sequence = 1;
  forged.done = true;
  const auto status = lcm_wire::EncodeStatus(forged, 3, boot + 3600ull * 1000000ull * 24 * 365);
  bus.publish(LcmStatusChannel("sec"), &status);
  send(boot, 2, 2.0);  // the real robot goes on
  Inbox after;
  b->Poll(after);
  ASSERT_EQ(after.separators.size(), 1u) << "the real robot's next message must get through";
  EXPECT_EQ(after.separators[0].values(0, 0), 2.0);
  EXPECT_TRUE(after.statuses.empty());
  const LcmTransportCounters c = b->counters();
  EXPECT_EQ(c.implausible, 4u);
  EXPECT_EQ(c.unconfirmed, 1u);
}

}  // namespace
}  // namespace asapp
