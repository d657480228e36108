// What only the in-process network does: coalescing of due separator messages on request.
// The transport contract every backend keeps (neighbours, status to all, order, payload,
// latency, clock, polling) runs in transport_contract_test.cc, in-process included.
#include <gtest/gtest.h>

#include <vector>

#include "asapp/transport/in_process_network.h"
#include "testing/test_messages.h"

namespace asapp {
namespace {

/// Robot 0 - 1 - 2 in a line: 0 and 2 are not neighbours.
const std::vector<std::vector<int>> kLine = {{1}, {0, 2}, {1}};

/// Keeps whatever it is handed, in order.
class Inbox : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override { separators.push_back(m); }
  void OnStatus(const StatusMessage& s) override { statuses.push_back(s); }
  std::vector<SeparatorMessage> separators;
  std::vector<StatusMessage> statuses;
};

using testing::Separators;
using testing::Status;

TEST(InProcessCoalescing, HandsOnOnlyTheNewestSeparatorsOfEachSenderAndEveryStatus) {
  InProcessNetworkOptions options;
  options.coalesce = true;
  InProcessNetwork network(kLine, options);
  auto left = network.Endpoint(0), middle = network.Endpoint(1), right = network.Endpoint(2);
  for (std::uint64_t k = 1; k <= 5; ++k) {
    left->PublishSeparators(Separators(0, k));
    right->PublishSeparators(Separators(2, 10 + k));
    left->PublishStatus(Status(0, k));
  }
  Inbox inbox;
  middle->Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 2u) << "one per sender";
  EXPECT_EQ(inbox.separators[0].robot, 0);
  EXPECT_EQ(inbox.separators[0].sequence, 5u);
  EXPECT_EQ(inbox.separators[1].robot, 2);
  EXPECT_EQ(inbox.separators[1].sequence, 15u);
  EXPECT_EQ(inbox.statuses.size(), 5u) << "statuses are never dropped";
  // Later polls still see later messages.
  left->PublishSeparators(Separators(0, 6));
  Inbox next;
  middle->Poll(next);
  ASSERT_EQ(next.separators.size(), 1u);
  EXPECT_EQ(next.separators[0].sequence, 6u);
}

TEST(InProcessCoalescing, OffByDefaultEveryMessageArrives) {
  InProcessNetwork network(kLine, InProcessNetworkOptions{});
  auto left = network.Endpoint(0), middle = network.Endpoint(1);
  for (std::uint64_t k = 1; k <= 5; ++k) left->PublishSeparators(Separators(0, k));
  Inbox inbox;
  middle->Poll(inbox);
  EXPECT_EQ(inbox.separators.size(), 5u);
}

}  // namespace
}  // namespace asapp
