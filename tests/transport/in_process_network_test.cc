// The transport contract, as one suite instantiated per backend: separators
// reach the sender's neighbours only, status records reach every other robot, an added latency
// holds messages back until it has passed, and messages from one sender arrive in order.
// In-process is the only backend so far; new ones add an instantiation.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <thread>

#include "asapp/transport/in_process_network.h"
#include "testing/test_messages.h"

namespace asapp {
namespace {

constexpr double kLatency = 0.05;        // seconds, real clock
constexpr double kDeliveryDeadline = 5.0;  // give up waiting for a delayed message after this
constexpr int kOrderedMessages = 200;

/// Robot 0 - 1 - 2 in a line: 0 and 2 are not neighbours.
const std::vector<std::vector<int>> kLine = {{1}, {0, 2}, {1}};

/// A team network of some backend: endpoints for robots 0..n-1.
class Network {
 public:
  virtual ~Network() = default;
  virtual Transport& endpoint(int robot) = 0;
};

class InProcess : public Network {
 public:
  InProcess(const std::vector<std::vector<int>>& neighbours, double latency)
      : network_(neighbours, InProcessNetworkOptions{latency}) {
    for (std::size_t a = 0; a < neighbours.size(); ++a) endpoints_.push_back(network_.Endpoint(static_cast<int>(a)));
  }
  Transport& endpoint(int robot) override { return *endpoints_[static_cast<std::size_t>(robot)]; }

 private:
  InProcessNetwork network_;
  std::vector<std::unique_ptr<Transport>> endpoints_;
};

struct Backend {
  std::string name;
  std::function<std::unique_ptr<Network>(const std::vector<std::vector<int>>&, double)> make;
};

/// Keeps whatever it is handed, in order.
class Inbox : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override {
    separators.push_back(m);
    order.push_back('s');
  }
  void OnStatus(const StatusMessage& s) override {
    statuses.push_back(s);
    order.push_back('t');
  }
  std::size_t size() const { return separators.size() + statuses.size(); }
  std::vector<SeparatorMessage> separators;
  std::vector<StatusMessage> statuses;
  std::string order;
};

using testing::Separators;

using testing::Status;

class TransportContract : public ::testing::TestWithParam<Backend> {
 protected:
  std::unique_ptr<Network> Make(double latency = 0.0) { return GetParam().make(kLine, latency); }
};

TEST_P(TransportContract, SeparatorsReachNeighboursOnly) {
  auto net = Make();
  net->endpoint(0).PublishSeparators(Separators(0, 1));
  net->endpoint(1).PublishSeparators(Separators(1, 1));
  Inbox inbox[3];
  for (int a = 0; a < 3; ++a) net->endpoint(a).Poll(inbox[a]);
  ASSERT_EQ(inbox[0].separators.size(), 1u);
  EXPECT_EQ(inbox[0].separators[0].robot, 1);
  ASSERT_EQ(inbox[1].separators.size(), 1u);
  EXPECT_EQ(inbox[1].separators[0].robot, 0);
  EXPECT_EQ(inbox[1].separators[0].poses, Separators(0, 1).poses);
  EXPECT_TRUE(inbox[1].separators[0].values.isApprox(Separators(0, 1).values));
  ASSERT_EQ(inbox[2].separators.size(), 1u) << "robot 2 neighbours robot 1";
  EXPECT_EQ(inbox[2].separators[0].robot, 1) << "robot 2 is no neighbour of robot 0";
  // Polling again yields nothing new.
  Inbox again;
  net->endpoint(1).Poll(again);
  EXPECT_EQ(again.size(), 0u);
}

TEST_P(TransportContract, StatusReachesEveryOtherRobot) {
  auto net = Make();
  net->endpoint(0).PublishStatus(Status(0, 4));
  Inbox inbox[3];
  for (int a = 0; a < 3; ++a) net->endpoint(a).Poll(inbox[a]);
  EXPECT_EQ(inbox[0].size(), 0u) << "no echo to the sender";
  for (int a : {1, 2}) {
    ASSERT_EQ(inbox[a].statuses.size(), 1u) << "robot " << a;
    EXPECT_EQ(inbox[a].statuses[0].robot, 0);
    EXPECT_EQ(inbox[a].statuses[0].sequence, 4u);
    EXPECT_DOUBLE_EQ(inbox[a].statuses[0].gradnorm, 2.0);
  }
}

TEST_P(TransportContract, DeliversACopy) {
  auto net = Make();
  SeparatorMessage m = Separators(1, 1);
  net->endpoint(1).PublishSeparators(m);
  m.values.setConstant(-1.0);  // the sender reuses its buffer
  Inbox inbox;
  net->endpoint(0).Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 1u);
  EXPECT_TRUE((inbox.separators[0].values.array() == 1.0).all());
}

// Real clock: poll without sleeping until the messages show up (bounded), and check that neither
// showed up before the latency had passed since it was sent.
TEST_P(TransportContract, LatencyDelaysDelivery) {
  auto net = Make(kLatency);
  Transport& sender = net->endpoint(0);
  Transport& receiver = net->endpoint(1);
  const double separators_sent = sender.Now();
  sender.PublishSeparators(Separators(0, 1));
  const double status_sent = sender.Now();
  sender.PublishStatus(Status(0, 1));
  Inbox inbox;
  receiver.Poll(inbox);
  if (receiver.Now() < separators_sent + kLatency) {
    EXPECT_EQ(inbox.size(), 0u) << "delivered before the latency passed";
  }
  int early_polls = 0;
  double separators_at = -1.0, status_at = -1.0;
  while (inbox.size() < 2 && receiver.Now() < separators_sent + kDeliveryDeadline) {
    const double before = receiver.Now();
    receiver.Poll(inbox);
    const double after = receiver.Now();
    if (separators_at < 0.0 && !inbox.separators.empty()) separators_at = after;
    if (status_at < 0.0 && !inbox.statuses.empty()) status_at = after;
    if (inbox.size() == 0 && before < separators_sent + kLatency) ++early_polls;
    std::this_thread::yield();
  }
  ASSERT_EQ(inbox.size(), 2u) << "not delivered within " << kDeliveryDeadline << " s";
  EXPECT_GE(separators_at, separators_sent + kLatency);
  EXPECT_GE(status_at, status_sent + kLatency);
  EXPECT_GT(early_polls, 0) << "no poll happened inside the latency window";
  ::testing::Test::RecordProperty("polls_before_delivery", early_polls);
}

TEST_P(TransportContract, PreservesTheOrderOfOneSender) {
  auto net = Make();
  std::string expected;
  for (int k = 1; k <= kOrderedMessages; ++k) {
    if (k % 3 == 0) {
      net->endpoint(1).PublishStatus(Status(1, static_cast<std::uint64_t>(k)));
      expected += 't';
    } else {
      net->endpoint(1).PublishSeparators(Separators(1, static_cast<std::uint64_t>(k)));
      expected += 's';
    }
  }
  Inbox inbox;
  net->endpoint(0).Poll(inbox);
  EXPECT_EQ(inbox.order, expected);
  for (std::size_t k = 1; k < inbox.separators.size(); ++k)
    EXPECT_LT(inbox.separators[k - 1].sequence, inbox.separators[k].sequence);
  for (std::size_t k = 1; k < inbox.statuses.size(); ++k)
    EXPECT_LT(inbox.statuses[k - 1].sequence, inbox.statuses[k].sequence);
}

TEST_P(TransportContract, ConcurrentSendersLoseNothing) {
  constexpr int kPerSender = 2000;
  auto net = Make();
  std::atomic<int> finished{0};
  std::thread a([&] {
    for (int k = 1; k <= kPerSender; ++k) net->endpoint(0).PublishStatus(Status(0, static_cast<std::uint64_t>(k)));
    ++finished;
  });
  std::thread b([&] {
    for (int k = 1; k <= kPerSender; ++k) net->endpoint(2).PublishSeparators(Separators(2, static_cast<std::uint64_t>(k)));
    ++finished;
  });
  Inbox inbox;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(kDeliveryDeadline);
  while (finished.load() < 2 && std::chrono::steady_clock::now() < deadline) {
    net->endpoint(1).Poll(inbox);  // the receiver drains while both write
    std::this_thread::yield();
  }
  a.join();
  b.join();
  net->endpoint(1).Poll(inbox);
  ASSERT_EQ(inbox.statuses.size(), static_cast<std::size_t>(kPerSender));
  ASSERT_EQ(inbox.separators.size(), static_cast<std::size_t>(kPerSender));
  for (int k = 0; k < kPerSender; ++k) {
    EXPECT_EQ(inbox.statuses[k].sequence, static_cast<std::uint64_t>(k + 1));
    EXPECT_EQ(inbox.separators[k].sequence, static_cast<std::uint64_t>(k + 1));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Backends, TransportContract,
    ::testing::Values(Backend{"in_process",
                              [](const std::vector<std::vector<int>>& n, double latency) -> std::unique_ptr<Network> {
                                return std::make_unique<InProcess>(n, latency);
                              }}),
    [](const ::testing::TestParamInfo<Backend>& info) { return info.param.name; });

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
