// The checks of the transport contract (the list is at the top of transport_contract.h), written
// once for every backend. Each check is a few phases; in a phase every robot plays a part with
// its own endpoint only, so a check runs alike with all endpoints in one process or one per MPI
// rank. A receiver waits by polling (bounded by kDeliveryDeadline), never by sleeping; after
// what it waits for has arrived it keeps polling for kSettle, so that what must not arrive has
// had its chance to.
#include "transport/transport_contract.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <thread>

#include "testing/test_messages.h"

namespace asapp::contract {

const std::vector<std::vector<int>>& Line() {
  static const std::vector<std::vector<int>> line = {{1}, {0, 2}, {1}};
  return line;
}

void Inbox::OnSeparators(const SeparatorMessage& m) {
  separators.push_back(m);
  order.push_back('s');
}

void Inbox::OnStatus(const StatusMessage& s) {
  statuses.push_back(s);
  order.push_back('t');
}

void Inbox::PollOnce(Transport& t) {
  t.Poll(*this);
  const double now = t.Now();
  separators_at.resize(separators.size(), now);
  statuses_at.resize(statuses.size(), now);
}

void TransportContract::SetUp() {
  if (GetParam().unavailable) {
    const std::string why = GetParam().unavailable();
    if (!why.empty()) GTEST_SKIP() << why;
  }
}

std::string BackendName(const ::testing::TestParamInfo<Backend>& info) { return info.param.name; }

namespace {

constexpr double kDeliveryDeadline = 5.0;  // s: give up waiting for a message after this
constexpr double kSettle = 0.03;           // s: keep polling after the awaited messages arrived
constexpr double kLatency = 0.2;           // s: the added latency of the latency check
constexpr double kClockTolerance = 1e-3;   // s: LCM converts send times through the system clock

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

/// Separators of `robot` tagged with publication number k (sequence and iteration k, values k).
SeparatorMessage SeparatorsOf(int robot, std::uint64_t k) {
  SeparatorMessage m = testing::Separators(robot, k);
  m.iteration = k;
  return m;
}

/// A status of `robot` tagged with publication number k (sequence and iteration k, gradnorm k/2).
StatusMessage StatusOf(int robot, std::uint64_t k) {
  StatusMessage s = testing::Status(robot, k);
  s.iteration = k;
  return s;
}

/// Polls until done() holds (true) or the deadline passed (false).
bool PollUntil(Transport& t, Inbox& in, const std::function<bool()>& done, double seconds = kDeliveryDeadline) {
  const auto start = Clock::now();
  while (!done()) {
    if (SecondsSince(start) > seconds) return false;
    in.PollOnce(t);
    std::this_thread::yield();
  }
  return true;
}

/// Polls for `seconds` (at least once).
void PollFor(Transport& t, Inbox& in, double seconds = kSettle) {
  const auto start = Clock::now();
  do {
    in.PollOnce(t);
    std::this_thread::yield();
  } while (SecondsSince(start) < seconds);
}

template <typename M>
std::size_t CountFrom(const std::vector<M>& got, int robot) {
  return static_cast<std::size_t>(std::count_if(got.begin(), got.end(), [&](const M& m) { return m.robot == robot; }));
}

/// The tag (iteration) of the last message from `robot`, 0 when none arrived.
template <typename M>
std::uint64_t LastTag(const std::vector<M>& got, int robot) {
  for (auto it = got.rbegin(); it != got.rend(); ++it)
    if (it->robot == robot) return it->iteration;
  return 0;
}

/// Per sender, delivered sequences and tags strictly increase (nothing older after newer, no
/// duplicates). The messages of the checks fit one LCM chunk, so one publication is one delivery.
/// One failure per sender, with the first offending pair and the number of offences.
template <typename M>
void ExpectNeverBackwards(const std::vector<M>& got, int receiver, const char* kind) {
  std::map<int, const M*> last;
  std::map<int, std::pair<std::string, int>> offences;  // sender -> (first, count)
  for (const M& m : got) {
    const auto it = last.find(m.robot);
    if (it != last.end() && !(it->second->sequence < m.sequence && it->second->iteration < m.iteration)) {
      auto& o = offences[m.robot];
      if (o.second++ == 0)
        o.first = "sequence " + std::to_string(m.sequence) + " (tag " + std::to_string(m.iteration) + ") after " +
                  std::to_string(it->second->sequence) + " (tag " + std::to_string(it->second->iteration) + ")";
    }
    last[m.robot] = &m;
  }
  for (const auto& [sender, o] : offences)
    ADD_FAILURE() << "robot " << receiver << " got " << kind << " of robot " << sender << " out of order or twice " << o.second
                  << " times, first " << o.first;
}

void ExpectNeverBackwards(const Inbox& in, int receiver) {
  ExpectNeverBackwards(in.separators, receiver, "separator");
  ExpectNeverBackwards(in.statuses, receiver, "status");
}

bool IsNeighbour(int a, int b) {
  const auto& n = Line()[static_cast<std::size_t>(a)];
  return std::find(n.begin(), n.end(), b) != n.end();
}

const std::vector<int> kAll = {0, 1, 2};

}  // namespace

TEST_P(TransportContract, SeparatorsReachNeighboursOnly) {
  auto team = Make();
  Inbox inbox[kRobots];
  team->Phase({{kAll, [](int a, Transport& t) { t.PublishSeparators(SeparatorsOf(a, 1)); }}});
  team->Phase({{kAll, [&](int a, Transport& t) {
                  Inbox& in = inbox[a];
                  const auto& mine = Line()[static_cast<std::size_t>(a)];
                  const bool all = PollUntil(t, in, [&] {
                    return std::all_of(mine.begin(), mine.end(), [&](int n) { return CountFrom(in.separators, n) > 0; });
                  });
                  EXPECT_TRUE(all) << "robot " << a << " did not hear every neighbour within " << kDeliveryDeadline << " s";
                  PollFor(t, in);
                  for (int from = 0; from < kRobots; ++from) {
                    EXPECT_EQ(CountFrom(in.separators, from), IsNeighbour(a, from) ? 1u : 0u)
                        << "separators of robot " << from << " at robot " << a
                        << (IsNeighbour(a, from) ? " (a neighbour that published once)" : " (no neighbour)");
                  }
                  EXPECT_TRUE(in.statuses.empty()) << "robot " << a << " got a status nobody published";
                }}});
}

TEST_P(TransportContract, StatusReachesEveryOtherRobot) {
  auto team = Make();
  Inbox inbox[kRobots];
  const auto tag = [](int robot) { return static_cast<std::uint64_t>(robot + 1); };
  team->Phase({{kAll, [&](int a, Transport& t) { t.PublishStatus(StatusOf(a, tag(a))); }}});
  team->Phase({{kAll, [&](int a, Transport& t) {
                  Inbox& in = inbox[a];
                  const bool all = PollUntil(t, in, [&] {
                    for (int from = 0; from < kRobots; ++from)
                      if (from != a && CountFrom(in.statuses, from) == 0) return false;
                    return true;
                  });
                  EXPECT_TRUE(all) << "robot " << a << " did not hear every other robot within " << kDeliveryDeadline << " s";
                  PollFor(t, in);
                  for (int from = 0; from < kRobots; ++from) {
                    EXPECT_EQ(CountFrom(in.statuses, from), from == a ? 0u : 1u) << "statuses of robot " << from << " at robot " << a;
                  }
                  for (const StatusMessage& s : in.statuses) {
                    EXPECT_EQ(s.iteration, tag(s.robot));
                    EXPECT_DOUBLE_EQ(s.gradnorm, 0.5 * static_cast<double>(tag(s.robot)));
                    if (promises().sequence_intact) {
                      EXPECT_EQ(s.sequence, tag(s.robot));
                    }
                  }
                  EXPECT_TRUE(in.separators.empty()) << "robot " << a << " got separators nobody published";
                }}});
}

namespace {

/// Robot 1's separators with every field set to something recognisable (kMaxPoses poses).
SeparatorMessage RichSeparators() {
  SeparatorMessage m = SeparatorsOf(1, 7);
  m.global_stamp = 12345;
  m.aligned = false;
  m.phase = SeparatorPhase::kChordalRotations;
  m.tree_depth = 2;
  m.poses = {3, 1000000007ULL, 42, (1ULL << 40) + 5};
  m.values.resize(kR, static_cast<Index>(kMaxPoses) * (kD + 1));
  for (Index j = 0; j < m.values.cols(); ++j) {
    const double sign = j % 2 ? -1.0 : 1.0;  // magnitudes from 2^-6 to 2^5, both signs
    for (Index i = 0; i < kR; ++i) m.values(i, j) = sign * std::ldexp(1.0 + 0.1 * static_cast<double>(i), static_cast<int>(j) - 6);
  }
  m.values(0, 0) = std::numeric_limits<double>::denorm_min();
  // Robust runs' owner weights: ids beyond 2^53 and weights at both ends of [0, 1].
  m.edge_weights = {{3, (1ULL << 60) + 1, 0.0}, {42, 3, 1.0}, {1000000007ULL, 42, 0.123456789012345}};
  return m;
}

StatusMessage RichStatus() {
  StatusMessage s = StatusOf(1, 5);
  s.iteration = 99;
  s.gradnorm = std::numeric_limits<double>::infinity();  // before a robot's first update
  s.ready = true;
  s.done = true;
  s.settled = false;
  s.gnc_max_r2 = 1234.5678;
  s.gnc_stage = 7;
  return s;
}

}  // namespace

TEST_P(TransportContract, PayloadArrivesIntactAsACopy) {
  auto team = Make();
  double before[kRobots] = {};
  SeparatorMessage sent = RichSeparators();  // outlives the receivers: a transport keeping a reference would show it
  StatusMessage status = RichStatus();
  team->Phase({{{0, 2}, [&](int a, Transport& t) { before[a] = t.Now(); }}});
  team->Phase({{{1}, [&](int, Transport& t) {
                 sent.send_time = t.Now();
                 t.PublishSeparators(sent);
                 status.send_time = t.Now();
                 t.PublishStatus(status);
                 sent.values.setConstant(-1.0);  // the sender reuses its buffers at once
                 sent.poses.assign(kMaxPoses, 0);
                 sent.edge_weights.clear();
                 status.gradnorm = 0.0;
               }}});
  const SeparatorMessage want = RichSeparators();
  const StatusMessage want_status = RichStatus();
  team->Phase({{{0, 2}, [&](int a, Transport& t) {
                  Inbox in;
                  PollUntil(t, in, [&] { return !in.separators.empty() && !in.statuses.empty(); });
                  ASSERT_EQ(in.separators.size(), 1u) << "robot " << a;
                  ASSERT_EQ(in.statuses.size(), 1u) << "robot " << a;
                  const SeparatorMessage& m = in.separators[0];
                  EXPECT_EQ(m.robot, 1);
                  EXPECT_EQ(m.iteration, want.iteration);
                  EXPECT_EQ(m.aligned, want.aligned);
                  EXPECT_EQ(m.phase, want.phase);
                  EXPECT_EQ(m.tree_depth, want.tree_depth);
                  EXPECT_EQ(m.d, want.d);
                  EXPECT_EQ(m.r, want.r);
                  EXPECT_EQ(m.poses, want.poses);
                  ASSERT_EQ(m.values.rows(), want.values.rows());
                  ASSERT_EQ(m.values.cols(), want.values.cols());
                  EXPECT_TRUE((m.values.array() == want.values.array()).all()) << "values changed on the way";
                  ASSERT_EQ(m.edge_weights.size(), want.edge_weights.size()) << "edge weights lost";
                  for (std::size_t k = 0; k < m.edge_weights.size(); ++k) {
                    EXPECT_EQ(m.edge_weights[k].i, want.edge_weights[k].i);
                    EXPECT_EQ(m.edge_weights[k].j, want.edge_weights[k].j);
                    EXPECT_EQ(m.edge_weights[k].weight, want.edge_weights[k].weight);
                  }
                  if (promises().sequence_intact) {
                    EXPECT_EQ(m.sequence, want.sequence);
                  }
                  if (promises().stamps_intact) {
                    EXPECT_EQ(m.global_stamp, want.global_stamp);
                  }
                  const StatusMessage& s = in.statuses[0];
                  EXPECT_EQ(s.robot, 1);
                  EXPECT_EQ(s.iteration, want_status.iteration);
                  EXPECT_EQ(s.gradnorm, want_status.gradnorm);
                  EXPECT_EQ(s.ready, want_status.ready);
                  EXPECT_EQ(s.done, want_status.done);
                  EXPECT_EQ(s.settled, want_status.settled);
                  EXPECT_EQ(s.gnc_max_r2, want_status.gnc_max_r2);
                  EXPECT_EQ(s.gnc_stage, want_status.gnc_stage);
                  if (promises().sequence_intact) {
                    EXPECT_EQ(s.sequence, want_status.sequence);
                  }
                  // Send times are on the receiver's clock: not before its reading in the phase
                  // before the send, not after the poll that delivered them.
                  EXPECT_GE(m.send_time, before[a] - kClockTolerance);
                  EXPECT_LE(m.send_time, in.separators_at[0] + kClockTolerance);
                  EXPECT_GE(s.send_time, before[a] - kClockTolerance);
                  EXPECT_LE(s.send_time, in.statuses_at[0] + kClockTolerance);
                }}});
}

namespace {

/// Robot 1's publications in OneSenderNeverGoesBackwards: every third one is a status.
bool PublishedAsStatus(std::uint64_t k) { return k % 3 == 0; }

/// What robot `a` holds of robot 1's publications 1..total once the last of each kind arrived.
void CheckOneSenderInbox(const Inbox& in, int a, std::uint64_t total, const Promises& promises) {
  std::string expected;
  std::uint64_t last_separators = 0;
  for (std::uint64_t k = 1; k <= total; ++k) {
    expected += PublishedAsStatus(k) ? 't' : 's';
    if (!PublishedAsStatus(k)) last_separators = k;
  }
  ExpectNeverBackwards(in, a);
  EXPECT_EQ(LastTag(in.separators, 1), last_separators) << "robot " << a;
  for (const SeparatorMessage& m : in.separators) {
    EXPECT_EQ(m.robot, 1);
    EXPECT_FALSE(PublishedAsStatus(m.iteration)) << "tag " << m.iteration << " was published as a status";
    EXPECT_TRUE((m.values.array() == static_cast<double>(m.iteration)).all())
        << "values of another publication than tag " << m.iteration;
    if (promises.sequence_intact) {
      EXPECT_EQ(m.sequence, m.iteration);
    }
  }
  for (const StatusMessage& s : in.statuses) {
    EXPECT_EQ(s.robot, 1);
    EXPECT_TRUE(PublishedAsStatus(s.iteration)) << "tag " << s.iteration << " was published as separators";
    EXPECT_DOUBLE_EQ(s.gradnorm, 0.5 * static_cast<double>(s.iteration));
    if (promises.sequence_intact) {
      EXPECT_EQ(s.sequence, s.iteration);
    }
  }
  if (promises.every_message) {
    EXPECT_EQ(in.order, expected) << "robot " << a << ": not every message in publication order";
  }
}

}  // namespace

TEST_P(TransportContract, OneSenderNeverGoesBackwards) {
  // Robot 1 publishes kRounds rounds of separators and statuses while 0 and 2 poll now and
  // then (under MPI at the same time); at the end both must hold its last of each kind.
  constexpr std::uint64_t kRounds = 5, kPerRound = 40, kTotal = kRounds * kPerRound;
  std::uint64_t last_separators = 0, last_status = 0;
  for (std::uint64_t k = 1; k <= kTotal; ++k) (PublishedAsStatus(k) ? last_status : last_separators) = k;
  auto team = Make();
  Inbox inbox[kRobots];
  const auto poll_some = [&](int a, Transport& t) {
    for (int p = 0; p < 3; ++p) inbox[a].PollOnce(t);
  };
  for (std::uint64_t round = 0; round < kRounds; ++round) {
    const auto publish = [&, round](int, Transport& t) {
      for (std::uint64_t k = round * kPerRound + 1; k <= (round + 1) * kPerRound; ++k) {
        if (PublishedAsStatus(k)) {
          t.PublishStatus(StatusOf(1, k));
        } else {
          t.PublishSeparators(SeparatorsOf(1, k));
        }
      }
    };
    team->Phase({{{1}, publish}, {{0, 2}, poll_some}});
  }
  // The sender keeps polling too (LCM sends a held-back separator set from Poll) and is listed
  // first, so that one process playing every part in turn lets it do so before the receivers.
  team->Phase({{{1}, [&](int a, Transport& t) {
                 PollFor(t, inbox[a]);
                 EXPECT_EQ(inbox[a].size(), 0u) << "the sender got its own messages back";
               }},
               {{0, 2}, [&](int a, Transport& t) {
                  Inbox& in = inbox[a];
                  const bool last = PollUntil(t, in, [&] {
                    return LastTag(in.separators, 1) == last_separators && LastTag(in.statuses, 1) == last_status;
                  });
                  EXPECT_TRUE(last) << "robot " << a << ": robot 1's last publications did not arrive within "
                                    << kDeliveryDeadline << " s (last tags " << LastTag(in.separators, 1) << ", "
                                    << LastTag(in.statuses, 1) << ")";
                  PollFor(t, in);
                  CheckOneSenderInbox(in, a, kTotal, promises());
                }}});
}

TEST_P(TransportContract, ConcurrentSendersNeverGoBackwards) {
  // Robot 0 publishes statuses and robot 2 separators as fast as they can while robot 1 polls
  // (concurrently where the backend runs robots at once). Robot 2 ends with one status, which
  // tells robot 1 it is done; its last separators may still be held back by its endpoint until
  // it polls again (LCM), which it does in the next phase, listed before robot 1's part.
  constexpr std::uint64_t kPerSender = 2000;
  auto team = Make();
  Inbox inbox[kRobots];
  const auto heard_last = [&](const Inbox& in) {
    return LastTag(in.statuses, 0) == kPerSender && LastTag(in.separators, 2) == kPerSender;
  };
  team->Phase({{{0}, [](int, Transport& t) {
                  for (std::uint64_t k = 1; k <= kPerSender; ++k) t.PublishStatus(StatusOf(0, k));
                }},
               {{2}, [](int, Transport& t) {
                  for (std::uint64_t k = 1; k <= kPerSender; ++k) t.PublishSeparators(SeparatorsOf(2, k));
                  t.PublishStatus(StatusOf(2, 1));
                }},
               {{1}, [&](int a, Transport& t) {
                  Inbox& in = inbox[a];
                  PollUntil(t, in, [&] { return LastTag(in.statuses, 0) == kPerSender && CountFrom(in.statuses, 2) > 0; });
                }}});
  // The senders hear each other's last status (and robot 2's endpoint gets to send what it held).
  team->Phase({{{0, 2}, [&](int a, Transport& t) {
                  const int other = 2 - a;
                  const std::uint64_t last = other == 0 ? kPerSender : 1;
                  EXPECT_TRUE(PollUntil(t, inbox[a], [&] { return LastTag(inbox[a].statuses, other) == last; }))
                      << "robot " << a << " missed robot " << other << "'s last status";
                  PollFor(t, inbox[a]);
                }},
               {{1}, [&](int a, Transport& t) {
                  Inbox& in = inbox[a];
                  EXPECT_TRUE(PollUntil(t, in, [&] { return heard_last(in); }))
                      << "the last publications did not arrive within " << kDeliveryDeadline << " s (last tags "
                      << LastTag(in.statuses, 0) << ", " << LastTag(in.separators, 2) << ")";
                  PollFor(t, in);
                }}});
  team->Phase({{kAll, [&](int a, Transport&) {
                  const Inbox& in = inbox[a];
                  ExpectNeverBackwards(in, a);
                  for (const SeparatorMessage& m : in.separators) {
                    EXPECT_TRUE(IsNeighbour(a, m.robot)) << "robot " << a << " got separators of robot " << m.robot;
                  }
                  if (a == 1 && promises().every_message) {
                    EXPECT_EQ(CountFrom(in.statuses, 0), kPerSender) << "not every status arrived";
                    EXPECT_EQ(CountFrom(in.separators, 2), kPerSender) << "not every separator message arrived";
                  }
                }}});
}

TEST_P(TransportContract, LatencyHoldsMessagesBack) {
  if (!promises().latency) GTEST_SKIP() << GetParam().name << " has no added latency";
  auto team = Make(TeamOptions{kLatency});
  team->Phase({{{0}, [](int, Transport& t) {
                  SeparatorMessage m = SeparatorsOf(0, 1);
                  m.send_time = t.Now();
                  t.PublishSeparators(m);
                  StatusMessage s = StatusOf(0, 1);
                  s.send_time = t.Now();
                  t.PublishStatus(s);
                }},
               {{1}, [](int, Transport& t) {
                  // Poll until both arrived; remember the polls that delivered nothing.
                  Inbox in;
                  std::vector<std::pair<double, double>> empty;  // [before, after] on t's clock
                  const auto start = Clock::now();
                  while (in.size() < 2 && SecondsSince(start) < kLatency + kDeliveryDeadline) {
                    const double before = t.Now();
                    const std::size_t had = in.size();
                    in.PollOnce(t);
                    if (in.size() == had) empty.emplace_back(before, t.Now());
                    std::this_thread::yield();
                  }
                  ASSERT_EQ(in.separators.size(), 1u) << "not delivered within " << kLatency + kDeliveryDeadline << " s";
                  ASSERT_EQ(in.statuses.size(), 1u) << "not delivered within " << kLatency + kDeliveryDeadline << " s";
                  const double sent = in.separators[0].send_time;
                  EXPECT_GE(in.separators_at[0], sent + kLatency) << "separators delivered before the latency passed";
                  EXPECT_GE(in.statuses_at[0], in.statuses[0].send_time + kLatency) << "status delivered before the latency passed";
                  const auto early = std::count_if(empty.begin(), empty.end(), [&](const std::pair<double, double>& p) {
                    return p.first >= sent && p.second < sent + kLatency;
                  });
                  EXPECT_GT(early, 0) << "no poll ran inside the latency window: the hold-back was not exercised";
                }}});
}

TEST_P(TransportContract, NowIsMonotonicSeconds) {
  auto team = Make();
  team->Phase({{kAll, [](int a, Transport& t) {
                  // Now() between polls for 20 ms of the steady clock: never backwards, and the
                  // elapsed Now() lies between the 20 ms waited and the steady time around it.
                  Inbox in;
                  const auto outer = Clock::now();
                  const double n0 = t.Now();
                  const auto inner = Clock::now();
                  double previous = n0;
                  int backwards = 0;
                  while (SecondsSince(inner) < 0.02) {
                    in.PollOnce(t);
                    const double n = t.Now();
                    if (n < previous) ++backwards;
                    previous = n;
                  }
                  const double n1 = t.Now();
                  const double around = SecondsSince(outer);
                  EXPECT_EQ(backwards, 0) << "robot " << a << ": Now() went backwards";
                  EXPECT_GE(n1 - n0, 0.02 - 1e-6) << "robot " << a << ": Now() does not count seconds";
                  EXPECT_LE(n1 - n0, around + 1e-6) << "robot " << a << ": Now() does not count seconds";
                }}});
}

TEST_P(TransportContract, PollNeverBlocks) {
  auto team = Make();
  team->Phase({{kAll, [](int a, Transport& t) {
                  // Nothing was published: each poll must return at once. The median of 21 polls
                  // against a generous bound, so that a descheduled process does not fail it.
                  Inbox in;
                  std::vector<double> took;
                  for (int k = 0; k < 21; ++k) {
                    const auto start = Clock::now();
                    t.Poll(in);
                    took.push_back(SecondsSince(start));
                  }
                  const double worst = *std::max_element(took.begin(), took.end());
                  std::nth_element(took.begin(), took.begin() + 10, took.end());
                  EXPECT_LT(took[10], 0.05) << "robot " << a << ": median poll " << took[10] << " s (worst " << worst << " s)";
                  EXPECT_EQ(in.size(), 0u) << "robot " << a << ": a fresh team delivered messages nobody published";
                }}});
}

}  // namespace asapp::contract
