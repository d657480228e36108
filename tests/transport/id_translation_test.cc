// IdTranslatingTransport: poses travel by vertex id; incoming poses whose id the receiving graph
// does not hold are left out (their columns with them), and a message with none left is dropped.
#include <gtest/gtest.h>

#include "asapp/graph/g2o_io.h"
#include "asapp/transport/id_translation.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

/// Hands the queued messages to the handler on Poll; remembers what was published.
class Loopback : public Transport {
 public:
  void PublishSeparators(const SeparatorMessage& m) override { published.push_back(m); }
  void PublishStatus(const StatusMessage&) override {}
  void Poll(MessageHandler& handler) override {
    for (const SeparatorMessage& m : incoming) handler.OnSeparators(m);
    incoming.clear();
  }
  double Now() const override { return 0.0; }
  std::vector<SeparatorMessage> incoming, published;
};

class Collect : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override { got.push_back(m); }
  void OnStatus(const StatusMessage&) override {}
  std::vector<SeparatorMessage> got;
};

SeparatorMessage Message(std::vector<std::uint64_t> ids, int d, int r) {
  SeparatorMessage m;
  m.robot = 1;
  m.d = d;
  m.r = r;
  m.poses = std::move(ids);
  m.values.resize(r, (d + 1) * static_cast<Index>(m.poses.size()));
  for (Index j = 0; j < m.values.cols(); ++j) m.values.col(j).setConstant(static_cast<double>(j));
  return m;
}

TEST(IdTranslatingTransport, LeavesOutUnknownPosesAndKeepsTheirNeighboursColumns) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));  // ids 0..11
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  const int d = 2, r = 3, b = d + 1;
  inner.incoming.push_back(Message({3, 999, 5}, d, r));
  Collect handler;
  wire.Poll(handler);
  ASSERT_EQ(handler.got.size(), 1u);
  const SeparatorMessage& m = handler.got[0];
  ASSERT_EQ(m.poses.size(), 2u);
  EXPECT_EQ(m.poses[0], static_cast<std::uint64_t>(graph.IndexOf(3)));
  EXPECT_EQ(m.poses[1], static_cast<std::uint64_t>(graph.IndexOf(5)));
  ASSERT_EQ(m.values.cols(), 2 * b);
  for (Index j = 0; j < b; ++j) {
    EXPECT_EQ(m.values(0, j), static_cast<double>(j));          // block of id 3
    EXPECT_EQ(m.values(0, b + j), static_cast<double>(2 * b + j));  // block of id 5 (third sent)
  }
  EXPECT_EQ(wire.unknown_poses(), 1u);
  EXPECT_EQ(wire.dropped(), 0u);
}

TEST(IdTranslatingTransport, DropsAMessageWithNoKnownPose) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  inner.incoming.push_back(Message({998, 999}, 2, 3));
  Collect handler;
  wire.Poll(handler);
  EXPECT_TRUE(handler.got.empty());
  EXPECT_EQ(wire.dropped(), 1u);
}

TEST(IdTranslatingTransport, PublishesVertexIds) {
  const PoseGraph graph = ReadG2o(testing::DataPath("tiny_2d.g2o"));
  Loopback inner;
  IdTranslatingTransport wire(inner, graph);
  wire.PublishSeparators(Message({0, 4}, 2, 3));  // indices
  ASSERT_EQ(inner.published.size(), 1u);
  EXPECT_EQ(inner.published[0].poses, (std::vector<std::uint64_t>{graph.id(0), graph.id(4)}));
}

}  // namespace
}  // namespace asapp
