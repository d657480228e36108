// FaultInjectingTransport over a fake inner transport (a queue the test fills, a clock the test
// sets), so every run is deterministic and nothing sleeps: pass-through when every rate is 0, the
// drop/duplicate/reorder/latency rules, option validation, the per-stream bound, reproducibility.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "asapp/common/errors.h"
#include "asapp/transport/fault_injection.h"
#include "testing/test_messages.h"

namespace asapp {
namespace {

/// The largest valid rate (rates are in [0, 1)): the coin comes up "fault" all but 2^-53 of the time.
const double kAlmostAlways = std::nextafter(1.0, 0.0);

/// One message as a handler saw it: kind ('s' separators, 't' status), sender, sequence.
using Entry = std::tuple<char, int, std::uint64_t>;

using testing::Separators;

/// Keeps whatever it is handed, in order.
class Inbox : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override {
    separators.push_back(m);
    log.emplace_back('s', m.robot, m.sequence);
  }
  void OnStatus(const StatusMessage& s) override {
    EXPECT_DOUBLE_EQ(s.gradnorm, 0.5 * static_cast<double>(s.sequence)) << "contents intact";
    log.emplace_back('t', s.robot, s.sequence);
  }
  std::size_t size() const { return log.size(); }
  std::vector<SeparatorMessage> separators;
  std::vector<Entry> log;
};

/// The inner transport: Poll hands over (and forgets) the messages the test queued with Arrive;
/// Now() is `now`; publications are recorded.
class FakeTransport : public Transport {
 public:
  void Arrive(char kind, int robot, std::uint64_t sequence) {
    queue_.emplace_back(kind, robot, sequence);
    arrived.emplace_back(kind, robot, sequence);
  }
  void PublishSeparators(const SeparatorMessage& m) override { published.emplace_back('s', m.robot, m.sequence); }
  void PublishStatus(const StatusMessage& s) override { published.emplace_back('t', s.robot, s.sequence); }
  void Poll(MessageHandler& handler) override {
    for (const auto& [kind, robot, sequence] : queue_) {
      if (kind == 's') {
        handler.OnSeparators(Separators(robot, sequence));
      } else {
        StatusMessage s;
        s.robot = robot;
        s.sequence = sequence;
        s.gradnorm = 0.5 * static_cast<double>(sequence);
        handler.OnStatus(s);
      }
    }
    queue_.clear();
  }
  double Now() const override { return now; }

  double now = 0.0;
  std::vector<Entry> arrived;    // everything that ever arrived, in order
  std::vector<Entry> published;  // everything published through the decorator

 private:
  std::vector<Entry> queue_;
};

/// Message k of a mixed stream: robots 0..3, every third a status record.
void ArriveMixed(FakeTransport& inner, std::uint64_t k) { inner.Arrive(k % 3 == 0 ? 't' : 's', static_cast<int>(k % 4), k); }

std::size_t Inversions(const std::vector<Entry>& log) {  // adjacent pairs out of sequence order
  std::size_t n = 0;
  for (std::size_t i = 1; i < log.size(); ++i) n += std::get<2>(log[i - 1]) > std::get<2>(log[i]);
  return n;
}

FaultInjectionOptions Faults(double drop, double duplicate, double reorder, double latency = 0.0,
                             double jitter = 0.0, std::uint64_t seed = 1) {
  FaultInjectionOptions o;
  o.drop_rate = drop;
  o.duplicate_rate = duplicate;
  o.reorder_rate = reorder;
  o.latency = latency;
  o.latency_jitter = jitter;
  o.seed = seed;
  return o;
}

struct Outcome {
  Inbox inbox;
  FaultInjectionCounters counters;
  std::size_t pending = 0;  // left at the end
};

/// Feeds `total` mixed messages in batches of `batch`, one Poll per batch (the clock advancing
/// 10 ms per Poll), then `tail` empty Polls.
Outcome RunMixed(const FaultInjectionOptions& options, std::uint64_t total, std::uint64_t batch, int tail) {
  FakeTransport inner;
  FaultInjectingTransport faulty(inner, options);
  Outcome run;
  for (std::uint64_t k = 0; k < total; ++k) {
    ArriveMixed(inner, k);
    if ((k + 1) % batch == 0 || k + 1 == total) {
      faulty.Poll(run.inbox);
      inner.now += 0.01;
    }
  }
  for (int t = 0; t < tail; ++t) {
    faulty.Poll(run.inbox);
    inner.now += 0.01;
  }
  run.counters = faulty.counters();
  run.pending = faulty.pending();
  return run;
}

TEST(FaultInjection, ZeroRatesPassEverythingThroughInOrder) {
  FakeTransport inner;
  inner.now = 3.0;
  FaultInjectingTransport faulty(inner, FaultInjectionOptions{});
  Inbox inbox;
  std::uint64_t k = 0;
  for (int poll = 0; poll < 5; ++poll) {
    // One large batch from one sender too: more than kMaxPendingPerStream at once must pass.
    const int count = poll == 2 ? 150 : 7;
    for (int j = 0; j < count; ++j) ArriveMixed(inner, poll == 2 ? 4 * k++ + 1 : k++);
    faulty.Poll(inbox);
    ASSERT_EQ(inbox.log, inner.arrived) << "poll " << poll << " hands over everything, in order";
    inner.now += 0.5;
  }
  for (const SeparatorMessage& m : inbox.separators) {
    EXPECT_EQ(m.poses, Separators(m.robot, m.sequence).poses);
    EXPECT_TRUE(m.values.isApprox(Separators(m.robot, m.sequence).values));
  }
  const FaultInjectionCounters& c = faulty.counters();
  EXPECT_EQ(c.received, inner.arrived.size());
  EXPECT_EQ(c.dropped + c.duplicated + c.reordered + c.delayed, 0u);
  EXPECT_EQ(faulty.pending(), 0u);
  // Publications and the clock go straight to the inner transport.
  faulty.PublishSeparators(Separators(2, 5));
  StatusMessage s;
  s.robot = 2;
  s.sequence = 6;
  faulty.PublishStatus(s);
  EXPECT_EQ(inner.published, (std::vector<Entry>{{'s', 2, 5}, {'t', 2, 6}}));
  EXPECT_DOUBLE_EQ(faulty.Now(), inner.now);
}

TEST(FaultInjection, DropRateDropsItsShare) {
  const Outcome run = RunMixed(Faults(0.3, 0, 0), 10000, 100, 0);
  const FaultInjectionCounters& c = run.counters;
  EXPECT_EQ(c.received, 10000u);
  EXPECT_GE(c.dropped, 2800u);
  EXPECT_LE(c.dropped, 3200u);
  EXPECT_EQ(run.inbox.size(), c.received - c.dropped) << "counters agree with what the handler saw";
  EXPECT_EQ(c.duplicated + c.reordered + c.delayed, 0u);
  EXPECT_EQ(Inversions(run.inbox.log), 0u) << "survivors keep their order";
}

TEST(FaultInjection, DuplicatesCarryTheSameSequence) {
  const Outcome run = RunMixed(Faults(0, 0.5, 0), 1000, 10, 0);
  std::map<Entry, int> copies;
  for (const Entry& e : run.inbox.log) ++copies[e];
  ASSERT_EQ(copies.size(), 1000u) << "every message delivered";
  std::uint64_t twice = 0;
  for (const auto& [entry, n] : copies) {
    EXPECT_TRUE(n == 1 || n == 2) << std::get<2>(entry) << " came " << n << " times";
    twice += n == 2;
  }
  EXPECT_EQ(twice, run.counters.duplicated);
  EXPECT_GE(twice, 400u);
  EXPECT_LE(twice, 600u);
  EXPECT_EQ(run.inbox.size(), 1000u + twice);
  const std::vector<SeparatorMessage>& seps = run.inbox.separators;
  for (std::size_t i = 1; i < seps.size(); ++i) {
    if (seps[i].sequence != seps[i - 1].sequence) continue;
    EXPECT_TRUE(seps[i].robot == seps[i - 1].robot && seps[i].values.isApprox(seps[i - 1].values));
  }
}

TEST(FaultInjection, ReorderDeliversHeldMessageAfterItsSuccessor) {
  FakeTransport inner;
  FaultInjectingTransport faulty(inner, Faults(0, 0, kAlmostAlways));
  Inbox inbox;
  inner.Arrive('s', 1, 1);
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.size(), 0u) << "held back";
  EXPECT_EQ(faulty.pending(), 1u);
  inner.Arrive('s', 1, 2);
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.log, (std::vector<Entry>{{'s', 1, 2}, {'s', 1, 1}}));
  // Within one batch: pairs swap (only one message is held at a time).
  for (std::uint64_t k = 3; k <= 6; ++k) inner.Arrive('t', 0, k);
  faulty.Poll(inbox);
  EXPECT_EQ(std::vector<Entry>(inbox.log.begin() + 2, inbox.log.end()),
            (std::vector<Entry>{{'t', 0, 4}, {'t', 0, 3}, {'t', 0, 6}, {'t', 0, 5}}));
  // A held message with no successor comes out by the second empty Poll.
  inner.Arrive('s', 1, 7);
  faulty.Poll(inbox);
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.size(), 6u) << "still held after one empty poll";
  faulty.Poll(inbox);
  ASSERT_EQ(inbox.size(), 7u) << "released after two empty polls";
  EXPECT_EQ(inbox.log.back(), Entry('s', 1, 7));
  EXPECT_EQ(faulty.counters().reordered, 4u);
  EXPECT_EQ(faulty.pending(), 0u);
}

TEST(FaultInjection, ReorderLosesNothing) {
  const Outcome run = RunMixed(Faults(0, 0, 0.5), 1001, 7, 2);
  EXPECT_EQ(run.inbox.size(), 1001u);
  EXPECT_EQ(std::set<Entry>(run.inbox.log.begin(), run.inbox.log.end()).size(), 1001u);
  EXPECT_EQ(run.pending, 0u);
  EXPECT_GT(run.counters.reordered, 100u);
  // Each held message lands right after its successor (one inversion), except a last one that
  // the empty Polls at the end release.
  EXPECT_LE(Inversions(run.inbox.log), run.counters.reordered);
  EXPECT_GE(Inversions(run.inbox.log) + 1, run.counters.reordered);
}

TEST(FaultInjection, LatencyHoldsMessagesUntilDue) {
  FakeTransport inner;
  inner.now = 10.0;
  FaultInjectingTransport faulty(inner, Faults(0, 0, 0, 0.5));
  Inbox inbox;
  inner.Arrive('s', 1, 1);
  inner.Arrive('t', 1, 1);
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.size(), 0u);
  inner.now = 10.499;
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.size(), 0u) << "not before arrival + latency";
  inner.now = 10.5;
  faulty.Poll(inbox);
  EXPECT_EQ(inbox.log, (std::vector<Entry>{{'s', 1, 1}, {'t', 1, 1}}));
  EXPECT_EQ(faulty.counters().delayed, 2u);
}

TEST(FaultInjection, JitterDelaysWithinItsRangeInDeliveryTimeOrder) {
  FakeTransport inner;
  FaultInjectingTransport faulty(inner, Faults(0, 0, 0, 1.0, 0.5));
  Inbox inbox;
  for (std::uint64_t k = 0; k < 50; ++k) inner.Arrive('s', static_cast<int>(k % 3), k);
  std::vector<double> delivered_at;
  for (int step = 0; step <= 200; ++step) {
    inner.now = 0.01 * step;
    faulty.Poll(inbox);
    delivered_at.resize(inbox.size(), inner.now);
  }
  ASSERT_EQ(inbox.size(), 50u);
  EXPECT_GE(delivered_at.front(), 1.0);
  EXPECT_LE(delivered_at.back(), 1.5 + 0.01);
  EXPECT_GT(Inversions(inbox.log), 0u) << "jitter reorders by delivery time";
}

TEST(FaultInjection, RejectsInvalidOptionsNamingTheFlag) {
  std::string error;
  EXPECT_TRUE(FaultInjectionOptions{}.IsValid(&error));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::string flag;
    double FaultInjectionOptions::*field;
    double value;
  };
  const std::vector<Case> cases = {
      {"--drop-rate", &FaultInjectionOptions::drop_rate, 1.0},
      {"--duplicate-rate", &FaultInjectionOptions::duplicate_rate, -0.1},
      {"--reorder-rate", &FaultInjectionOptions::reorder_rate, nan},
      {"--reorder-rate", &FaultInjectionOptions::reorder_rate, 1.0},
      {"--latency ", &FaultInjectionOptions::latency, -1.0},  // the space: not --latency-jitter
      {"--latency ", &FaultInjectionOptions::latency, nan},
      {"--latency-jitter", &FaultInjectionOptions::latency_jitter, inf},
  };
  FakeTransport inner;
  for (const Case& c : cases) {
    FaultInjectionOptions options;
    options.*c.field = c.value;
    error.clear();
    EXPECT_FALSE(options.IsValid(&error)) << c.flag << " = " << c.value;
    EXPECT_NE(error.find(c.flag), std::string::npos) << error;
    EXPECT_FALSE(options.IsValid(nullptr));
    try {
      FaultInjectingTransport faulty(inner, options);
      ADD_FAILURE() << "accepted invalid " << c.flag;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(c.flag), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(Faults(1.5, 0, 0).IsValid(&error));
  EXPECT_EQ(error, "expected --drop-rate in [0, 1), found '1.5'");
}

TEST(FaultInjection, BoundsPendingMessagesPerStream) {
  FakeTransport inner;
  FaultInjectingTransport faulty(inner, Faults(0, 0, 0, 100.0));
  Inbox inbox;
  for (std::uint64_t k = 1; k <= 200; ++k) inner.Arrive('s', 1, k);
  for (std::uint64_t k = 1; k <= 10; ++k) inner.Arrive('t', 1, k);  // another kind: its own bound
  for (std::uint64_t k = 1; k <= 5; ++k) inner.Arrive('s', 2, k);  // another sender
  faulty.Poll(inbox);
  const std::size_t bound = FaultInjectingTransport::kMaxPendingPerStream;
  EXPECT_EQ(bound, 64u);
  EXPECT_EQ(faulty.pending(), bound + 10 + 5);
  EXPECT_EQ(faulty.counters().dropped, 200 - bound);
  // A second batch of the same stream pushes out more of the oldest.
  inner.now = 1.0;
  for (std::uint64_t k = 201; k <= 210; ++k) inner.Arrive('s', 1, k);
  faulty.Poll(inbox);
  EXPECT_EQ(faulty.pending(), bound + 10 + 5);
  EXPECT_EQ(faulty.counters().dropped, 210 - bound);
  EXPECT_EQ(inbox.size(), 0u);
  inner.now = 101.0;
  faulty.Poll(inbox);
  std::vector<std::uint64_t> robot1;
  for (const SeparatorMessage& m : inbox.separators)
    if (m.robot == 1) robot1.push_back(m.sequence);
  ASSERT_EQ(robot1.size(), bound);
  EXPECT_EQ(robot1.front(), 210 - bound + 1) << "the oldest were dropped";
  EXPECT_EQ(robot1.back(), 210u);
  EXPECT_EQ(inbox.size(), bound + 10 + 5);
  EXPECT_EQ(faulty.pending(), 0u);
  EXPECT_EQ(faulty.counters().received, inbox.size() + faulty.counters().dropped);
}

TEST(FaultInjection, SameSeedSameFaultsOtherSeedOthers) {
  const Outcome a = RunMixed(Faults(0.2, 0.2, 0.3, 0.02, 0.05, 7), 2000, 13, 10);
  const Outcome b = RunMixed(Faults(0.2, 0.2, 0.3, 0.02, 0.05, 7), 2000, 13, 10);
  const Outcome c = RunMixed(Faults(0.2, 0.2, 0.3, 0.02, 0.05, 8), 2000, 13, 10);
  EXPECT_EQ(a.inbox.log, b.inbox.log);
  EXPECT_NE(a.inbox.log, c.inbox.log);
  for (const Outcome* run : {&a, &b, &c}) {
    const FaultInjectionCounters& k = run->counters;
    EXPECT_TRUE(k.dropped > 0 && k.duplicated > 0 && k.reordered > 0);
    EXPECT_EQ(k.delayed, k.received - k.dropped);
    EXPECT_EQ(run->pending, 0u);
    EXPECT_EQ(run->inbox.size(), k.received - k.dropped + k.duplicated) << "nothing lost beyond the drops";
  }
  EXPECT_EQ(a.counters.dropped, b.counters.dropped);
  EXPECT_EQ(a.counters.duplicated, b.counters.duplicated);
  EXPECT_EQ(a.counters.reordered, b.counters.reordered);
}

}  // namespace
}  // namespace asapp
