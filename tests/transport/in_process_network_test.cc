// What only the in-process network does: newest-wins coalescing on request (the threads
// executor's setting), with a mailbox whose size stays bounded however fast a sender publishes.
// The transport contract every backend keeps (neighbours, status to all, order, payload,
// latency, clock, polling) runs in transport_contract_test.cc, in-process included.
#include <gtest/gtest.h>

#include <algorithm>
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

TEST(InProcessCoalescing, HandsOnOnlyTheNewestMessageOfEachSenderAndKind) {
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
  // Statuses too: a receiver keeps only a sender's newest status (Agent::OnStatus).
  ASSERT_EQ(inbox.statuses.size(), 1u) << "one per sender";
  EXPECT_EQ(inbox.statuses[0].robot, 0);
  EXPECT_EQ(inbox.statuses[0].sequence, 5u);
  EXPECT_EQ(inbox.statuses[0].gradnorm, 2.5);
  // Later polls still see later messages.
  left->PublishSeparators(Separators(0, 6));
  Inbox next;
  middle->Poll(next);
  ASSERT_EQ(next.separators.size(), 1u);
  EXPECT_EQ(next.separators[0].sequence, 6u);
}

TEST(InProcessCoalescing, AFloodedMailboxHoldsOneMessagePerSenderAndKind) {
  InProcessNetworkOptions options;
  options.coalesce = true;
  InProcessNetwork network(kLine, options);
  auto left = network.Endpoint(0), middle = network.Endpoint(1), right = network.Endpoint(2);
  constexpr std::uint64_t kFlood = 20000;
  for (std::uint64_t k = 1; k <= kFlood; ++k) {
    left->PublishSeparators(Separators(0, k));
    left->PublishStatus(Status(0, k));
    ASSERT_LE(network.Held(1), 2u) << "after " << k << " publications";
  }
  right->PublishStatus(Status(2, 7));
  EXPECT_EQ(network.Held(1), 3u) << "left's separators and status, right's status";
  EXPECT_EQ(network.Held(2), 1u) << "left's status only (right is not its neighbour)";
  Inbox inbox;
  middle->Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 1u);
  EXPECT_EQ(inbox.separators[0].sequence, kFlood) << "the newest is the one handed on";
  EXPECT_EQ(inbox.separators[0].values(0, 0), static_cast<double>(kFlood));
  ASSERT_EQ(inbox.statuses.size(), 2u);
  EXPECT_EQ(inbox.statuses[0].robot, 0);
  EXPECT_EQ(inbox.statuses[0].sequence, kFlood);
  EXPECT_EQ(inbox.statuses[1].robot, 2);
  EXPECT_EQ(network.Held(1), 0u);
}

TEST(InProcessCoalescing, WithLatencyTheMailboxStaysBoundedAndMessagesStillArriveLate) {
  InProcessNetworkOptions options;
  options.coalesce = true;
  options.latency = 0.05;
  InProcessNetwork network(kLine, options);
  auto left = network.Endpoint(0), middle = network.Endpoint(1);
  const std::size_t bound = InProcessNetworkOptions::kLatencySlots + 2;
  // Publish as fast as possible for four latencies while the receiver never polls, then go on
  // while it polls: a handed-on message is never early, and never much older than the newest one
  // due at that poll (the one that keeping every message would hand on).
  const double slot = options.latency / InProcessNetworkOptions::kLatencySlots;
  constexpr double kClockSlack = 0.01;  // s: a sender descheduled between stamping and publishing
  std::vector<double> published_by;       // [k - 1]: the clock after publication k returned
  std::size_t most_held = 0;
  std::uint64_t k = 0, handed_on = 0, newest_seen = 0;
  while (network.Now() < 8 * options.latency) {
    SeparatorMessage m = Separators(0, ++k);
    m.send_time = network.Now();
    left->PublishSeparators(m);
    published_by.push_back(network.Now());
    most_held = std::max(most_held, network.Held(1));
    if (network.Now() < 4 * options.latency) continue;
    const double poll_at = network.Now();
    Inbox inbox;
    middle->Poll(inbox);
    const double after = network.Now();
    // The newest publication certainly due at poll_at.
    const auto due_end = std::upper_bound(published_by.begin(), published_by.end(), poll_at - options.latency);
    for (const SeparatorMessage& got : inbox.separators) {
      ++handed_on;
      EXPECT_GT(got.sequence, newest_seen) << "older after newer";
      newest_seen = got.sequence;
      EXPECT_GE(after - got.send_time, options.latency) << "handed on before its latency";
      if (due_end != published_by.begin()) {
        const double newest_due_sent = *(due_end - 1);
        EXPECT_LE(newest_due_sent - got.send_time, 2 * slot + kClockSlack) << "much older than the newest due";
      }
    }
  }
  EXPECT_GT(k, 1000u) << "the flood was too slow to test anything";
  EXPECT_LE(most_held, bound);
  EXPECT_GT(handed_on, 10u) << "a steady flood must not starve the receiver";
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
