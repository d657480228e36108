// LcmTransport over memq:// (one LCM instance, several endpoints): round trips of every message
// kind with chunking, the wire layout check against the generated encoders, rejection of hostile
// or inconsistent buffers, restart-aware newest-wins, and a team of agents converging to the
// certified optimum while the receive path drops, duplicates and reorders messages.
#include <gtest/gtest.h>

#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <random>
#include <thread>
#include <chrono>

#include "asapp/agent/agent.h"
#include "engine/agent_setup.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rounding.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/transport/lcm_transport.h"
#include "lcm_test_util.h"
#include "lcm_wire.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::Encode;
using testing::Inbox;

LcmTransportOptions Endpoint(int robot, int robots, std::vector<int> neighbours) {
  LcmTransportOptions o;
  o.url = "memq://";
  o.team = "unit";
  o.robot = robot;
  o.num_robots = robots;
  o.d = 3;
  o.r = 5;
  o.neighbours = std::move(neighbours);
  o.receive_thread = false;
  o.min_publish_interval = 0.0;  // every publication goes out (coalescing has its own test)
  return o;
}

std::unique_ptr<LcmTransport> Make(lcm::LCM& bus, const LcmTransportOptions& o) {
  std::string error;
  auto t = LcmTransport::CreateShared(o, &bus, &error);
  EXPECT_TRUE(t) << error;
  return t;
}

SeparatorMessage Separators(int robot, std::size_t poses, std::uint64_t sequence, double fill) {
  SeparatorMessage m;
  m.robot = robot;
  m.sequence = sequence;
  m.d = 3;
  m.r = 5;
  for (std::size_t k = 0; k < poses; ++k) m.poses.push_back(1000 + k);
  m.values = Matrix::Constant(5, 4 * static_cast<Index>(poses), fill);
  for (Index c = 0; c < m.values.cols(); ++c) m.values(c % 5, c) = fill + static_cast<double>(c);
  return m;
}

TEST(LcmTransport, RoundTripOfSeparatorsInChunksAndStatus) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  LcmTransportOptions a = Endpoint(0, 2, {1}), b = Endpoint(1, 2, {0});
  a.max_message_bytes = 4096;  // 100 poses of 5 x 4 doubles: several chunks
  auto ta = Make(bus, a), tb = Make(bus, b);
  ASSERT_TRUE(ta && tb);
  SeparatorMessage sent = Separators(0, 100, 7, 0.5);
  sent.phase = SeparatorPhase::kChordalFinal;
  ta->PublishSeparators(sent);
  StatusMessage status;
  status.robot = 0;
  status.sequence = 3;
  status.iteration = 42;
  status.gradnorm = std::numeric_limits<double>::infinity();
  status.ready = true;
  ta->PublishStatus(status);
  Inbox inbox_b, inbox_a;
  tb->Poll(inbox_b);
  ta->Poll(inbox_a);
  EXPECT_TRUE(inbox_a.separators.empty() && inbox_a.statuses.empty()) << "own messages must not come back";
  ASSERT_GT(inbox_b.separators.size(), 2u) << "expected the set to be split into chunks";
  Matrix values(5, 400);
  std::vector<bool> seen(100, false);
  std::uint64_t last_sequence = 0;
  for (const SeparatorMessage& m : inbox_b.separators) {
    EXPECT_EQ(m.robot, 0);
    EXPECT_EQ(m.phase, SeparatorPhase::kChordalFinal);
    EXPECT_GT(m.sequence, last_sequence) << "chunks must carry increasing receiver-side sequences";
    last_sequence = m.sequence;
    for (std::size_t k = 0; k < m.poses.size(); ++k) {
      const std::size_t slot = static_cast<std::size_t>(m.poses[k] - 1000);
      ASSERT_LT(slot, 100u);
      seen[slot] = true;
      values.middleCols(static_cast<Index>(slot) * 4, 4) = m.values.middleCols(static_cast<Index>(k) * 4, 4);
    }
  }
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](bool s) { return s; }));
  EXPECT_EQ((values - sent.values).norm(), 0.0);
  ASSERT_EQ(inbox_b.statuses.size(), 1u);
  EXPECT_EQ(inbox_b.statuses[0].iteration, 42u);
  EXPECT_TRUE(std::isinf(inbox_b.statuses[0].gradnorm));
  EXPECT_TRUE(inbox_b.statuses[0].ready);
  EXPECT_EQ(ta->counters().own, 1u);  // its status looped back; separators are not subscribed
  EXPECT_EQ(tb->counters().rejected + tb->counters().malformed, 0u);
}

TEST(LcmTransport, CoalescesSeparatorSetsPublishedFasterThanTheMinimumInterval) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  LcmTransportOptions a = Endpoint(0, 2, {1}), b = Endpoint(1, 2, {0});
  a.min_publish_interval = 0.05;
  auto ta = Make(bus, a), tb = Make(bus, b);
  ASSERT_TRUE(ta && tb);
  Inbox inbox_a, inbox_b;
  for (int k = 1; k <= 20; ++k) ta->PublishSeparators(Separators(0, 3, static_cast<std::uint64_t>(k), k));
  tb->Poll(inbox_b);
  ASSERT_EQ(inbox_b.separators.size(), 1u) << "only the first set may leave within the interval";
  EXPECT_EQ(inbox_b.separators[0].values(0, 1), 1.0);
  EXPECT_EQ(ta->counters().coalesced, 19u);
  // Before the interval is over a Poll keeps holding; after it, the newest held set (20) leaves.
  ta->Poll(inbox_a);
  inbox_b.separators.clear();
  tb->Poll(inbox_b);
  EXPECT_TRUE(inbox_b.separators.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  ta->Poll(inbox_a);
  tb->Poll(inbox_b);
  ASSERT_EQ(inbox_b.separators.size(), 1u);
  EXPECT_EQ(inbox_b.separators[0].values(0, 1), 20.0) << "the held set must be the newest one";
  // FlushSeparators sends a held set at once (end of a run).
  ta->PublishSeparators(Separators(0, 3, 21, 21.0));
  inbox_b.separators.clear();
  tb->Poll(inbox_b);
  EXPECT_TRUE(inbox_b.separators.empty());
  ta->FlushSeparators();
  tb->Poll(inbox_b);
  ASSERT_EQ(inbox_b.separators.size(), 1u);
  EXPECT_EQ(inbox_b.separators[0].values(0, 1), 21.0);
  EXPECT_EQ(ta->counters().messages_sent, 3u);
}

TEST(LcmTransport, TeamHelloAndPoseSetRoundTrip) {
  lcm::LCM bus("memq://");
  LcmTransportOptions a = Endpoint(0, 3, {1}), b = Endpoint(1, 3, {0});
  a.max_message_bytes = 2048;
  auto ta = Make(bus, a), tb = Make(bus, b);
  ASSERT_TRUE(ta && tb);
  std::mt19937 rng(3);
  LcmTeamRecord team;
  team.lift = RandomLift(5, 3, rng);
  team.anchor_valid = true;
  team.anchor = Matrix::Random(5, 4);
  team.gathered = {2};
  team.gather = true;
  team.snapshots = true;
  ta->PublishTeam(team);
  LcmHello hello;
  hello.num_poses = 20;
  hello.neighbours = {1, 2};
  hello.gershgorin_bound = 4.5;
  ta->PublishHello(hello);
  LcmPoseSet set;
  set.final = true;
  set.sequence = 1;
  for (std::uint64_t k = 0; k < 30; ++k) set.pose_ids.push_back(k);
  set.values = Matrix::Random(5, 120);
  set.report = {99.0, 0.5, -1.0};
  tb->PublishPoseSet(set);
  tb->Drain(0);
  const auto got = tb->LatestTeam();
  ASSERT_TRUE(got);
  EXPECT_TRUE(got->gather && got->snapshots && got->anchor_valid && !got->anchor_final);
  EXPECT_EQ((got->lift - team.lift).norm(), 0.0);
  EXPECT_EQ((got->anchor - team.anchor).norm(), 0.0);
  EXPECT_EQ(got->gathered, std::vector<int>{2});
  const auto hellos = tb->Hellos();
  ASSERT_EQ(hellos.size(), 1u);
  EXPECT_EQ(hellos[0].neighbours, (std::vector<int>{1, 2}));
  const auto sets = ta->TakePoseSets();
  ASSERT_EQ(sets.size(), 1u) << "chunks must be reassembled into one set";
  EXPECT_EQ(sets[0].robot, 1);
  EXPECT_EQ(sets[0].pose_ids, set.pose_ids);
  EXPECT_EQ((sets[0].values - set.values).norm(), 0.0);
  EXPECT_EQ(sets[0].report, set.report) << "the record travels as given";
}

TEST(LcmWire, LayoutCheckAgreesWithTheGeneratedEncoders) {
  using lcm_wire::WireType;
  SeparatorMessage m = Separators(1, 7, 1, 0.25);
  const auto chunks = lcm_wire::EncodeSeparators(m, 2, 5, 3);
  ASSERT_EQ(chunks.size(), 3u);
  for (const auto& c : chunks) {
    std::vector<std::uint8_t> buf = Encode(c);
    EXPECT_TRUE(lcm_wire::CheckLayout(WireType::kSeparators, buf.data(), buf.size()));
    EXPECT_FALSE(lcm_wire::CheckLayout(WireType::kSeparators, buf.data(), buf.size() - 1));
    EXPECT_FALSE(lcm_wire::CheckLayout(WireType::kStatus, buf.data(), buf.size()));
  }
  lcm_wire::Expect e;
  StatusMessage s;
  s.robot = 1;
  std::vector<std::uint8_t> st = Encode(lcm_wire::EncodeStatus(s, 2, 5));
  EXPECT_TRUE(lcm_wire::CheckLayout(WireType::kStatus, st.data(), st.size()));
  LcmHello h;
  h.num_poses = 3;
  h.neighbours = {0};
  std::vector<std::uint8_t> he = Encode(lcm_wire::EncodeHello(h, e, 5, 1));
  EXPECT_TRUE(lcm_wire::CheckLayout(WireType::kHello, he.data(), he.size()));
  LcmTeamRecord t;
  t.lift = Matrix::Identity(5, 3);
  t.anchor_valid = true;
  t.anchor = Matrix::Zero(5, 4);
  t.gathered = {0, 1};
  std::vector<std::uint8_t> te = Encode(lcm_wire::EncodeTeam(t, e, 5, 1));
  EXPECT_TRUE(lcm_wire::CheckLayout(WireType::kTeam, te.data(), te.size()));
  LcmPoseSet p;
  p.pose_ids = {1, 2};
  p.values = Matrix::Zero(5, 8);
  for (const auto& g : lcm_wire::EncodePoseSet(p, e, 5, 100)) {
    std::vector<std::uint8_t> ga = Encode(g);
    EXPECT_TRUE(lcm_wire::CheckLayout(WireType::kGather, ga.data(), ga.size()));
  }
}

// Robust runs: edge weights ride on a separator set's first chunk only and must lie in [0, 1];
// a final pose set's weights are sliced over its chunks and put back together in order.
TEST(LcmWire, EdgeWeightsOnTheFirstChunkAndInPoseSets) {
  SeparatorMessage m = Separators(1, 7, 1, 0.25);
  m.edge_weights = {{1000, 1001, 0.0}, {1002, (1ULL << 62) + 3, 1.0}};
  const auto chunks = lcm_wire::EncodeSeparators(m, 2, 5, 3);
  ASSERT_EQ(chunks.size(), 3u);
  lcm_wire::Expect e;
  e.num_robots = 2;
  SeparatorMessage got;
  std::string why;
  ASSERT_TRUE(lcm_wire::ValidateSeparators(chunks[0], e, &got, &why)) << why;
  ASSERT_EQ(got.edge_weights.size(), 2u);
  EXPECT_EQ(got.edge_weights[1].j, (1ULL << 62) + 3);
  EXPECT_EQ(got.edge_weights[1].weight, 1.0);
  ASSERT_TRUE(lcm_wire::ValidateSeparators(chunks[1], e, &got, &why)) << why;
  EXPECT_TRUE(got.edge_weights.empty());
  auto heavy = chunks[0];
  heavy.weights[0] = 1.5;
  EXPECT_FALSE(lcm_wire::ValidateSeparators(heavy, e, &got, &why));
  heavy.weights[0] = std::nan("");
  EXPECT_FALSE(lcm_wire::ValidateSeparators(heavy, e, &got, &why));
  auto misplaced = chunks[1];
  misplaced.num_weights = 1;
  misplaced.weight_i = {1};
  misplaced.weight_j = {2};
  misplaced.weights = {0.5};
  EXPECT_FALSE(lcm_wire::ValidateSeparators(misplaced, e, &got, &why)) << "weights on a later chunk";
  auto short_arrays = chunks[0];
  short_arrays.weight_j.pop_back();
  EXPECT_FALSE(lcm_wire::ValidateSeparators(short_arrays, e, &got, &why));

  lcm::LCM bus("memq://");
  LcmTransportOptions a = Endpoint(0, 3, {1}), b = Endpoint(1, 3, {0});
  a.max_message_bytes = 1024;
  auto ta = Make(bus, a), tb = Make(bus, b);
  ASSERT_TRUE(ta && tb);
  LcmPoseSet set;
  set.final = true;
  set.sequence = 1;
  set.pose_ids = {1, 2};
  set.values = Matrix::Random(5, 8);
  for (std::uint64_t k = 0; k < 120; ++k) (k % 3 ? set.owned_weights : set.held_weights).push_back({k, k + 1, 0.01 * static_cast<double>(k % 101)});
  tb->PublishPoseSet(set);
  ta->Drain(0);
  const auto sets = ta->TakePoseSets();
  ASSERT_EQ(sets.size(), 1u) << "chunks must be reassembled into one set";
  ASSERT_EQ(sets[0].owned_weights.size(), set.owned_weights.size());
  ASSERT_EQ(sets[0].held_weights.size(), set.held_weights.size());
  for (std::size_t k = 0; k < set.owned_weights.size(); ++k) {
    EXPECT_EQ(sets[0].owned_weights[k].i, set.owned_weights[k].i);
    EXPECT_EQ(sets[0].owned_weights[k].weight, set.owned_weights[k].weight);
  }
  EXPECT_EQ(sets[0].held_weights.back().j, set.held_weights.back().j);
}

TEST(LcmTransport, RejectsHostileAndInconsistentMessages) {
  lcm::LCM bus("memq://");
  auto tb = Make(bus, Endpoint(1, 3, {0, 2}));
  ASSERT_TRUE(tb);
  const std::string channel = LcmSeparatorChannel("unit", 0);
  auto good = lcm_wire::EncodeSeparators(Separators(0, 2, 1, 0.1), 3, 77, 10).front();
  // 1. garbage bytes; 2. a huge pose count with a short buffer (must never allocate it).
  std::vector<std::uint8_t> garbage(100, 0xab);
  bus.publish(channel, garbage.data(), static_cast<unsigned>(garbage.size()));
  std::vector<std::uint8_t> huge = Encode(good);
  const std::size_t count_at = 8 + 4 + 4 + 8 + 8 + 8 + 8 + 1 + 1 + 2 + 2 + 1 + 2;
  huge[count_at] = 0x7f;
  huge[count_at + 1] = huge[count_at + 2] = huge[count_at + 3] = 0xff;
  bus.publish(channel, huge.data(), static_cast<unsigned>(huge.size()));
  // 3-7: decodable but inconsistent.
  auto nan = good;
  nan.values[3] = std::nan("");
  auto bad_d = good;
  bad_d.d = 4;
  auto bad_count = good;
  bad_count.num_values -= 5;
  bad_count.values.resize(static_cast<std::size_t>(bad_count.num_values));
  auto bad_team = good;
  bad_team.num_robots = 4;
  auto low_rank = good;
  low_rank.r = 2;
  auto bad_phase = good;
  bad_phase.phase = 3;  // no such phase: the decoder must refuse it
  for (const auto& m : {nan, bad_d, bad_count, bad_team, low_rank, bad_phase}) bus.publish(channel, &m);
  // 8: a message naming the receiver itself, from another process (impostor).
  auto impostor = lcm_wire::EncodeSeparators(Separators(1, 2, 1, 0.1), 3, 78, 10).front();
  bus.publish(LcmStatusChannel("unit"), &impostor);  // wrong type on the status channel: malformed
  StatusMessage s;
  s.robot = 1;
  const auto impostor_status = lcm_wire::EncodeStatus(s, 3, 78);
  bus.publish(LcmStatusChannel("unit"), &impostor_status);
  Inbox inbox;
  tb->Poll(inbox);
  EXPECT_TRUE(inbox.separators.empty());
  const LcmTransportCounters c = tb->counters();
  EXPECT_EQ(c.malformed, 3u);
  EXPECT_EQ(c.rejected, 6u);
  EXPECT_EQ(c.impostors, 1u);
  // The good message still goes through afterwards.
  bus.publish(channel, &good);
  tb->Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 1u);
  EXPECT_EQ(inbox.separators[0].poses.size(), 2u);
}

TEST(LcmTransport, NewestWinsPerIncarnationAndRestartsAreTaken) {
  lcm::LCM bus("memq://");
  auto tb = Make(bus, Endpoint(1, 2, {0}));
  ASSERT_TRUE(tb);
  const std::string channel = LcmSeparatorChannel("unit", 0);
  auto send = [&](std::uint64_t boot, std::uint64_t seq, double fill) {
    bus.publish(channel, &lcm_wire::EncodeSeparators(Separators(0, 1, seq, fill), 2, boot, 10).front());
  };
  Inbox inbox;
  send(100, 5, 5.0);
  send(100, 5, 5.5);  // duplicate sequence
  send(100, 4, 4.0);  // reordered: older
  tb->Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 1u);
  EXPECT_EQ(inbox.separators[0].values(0, 0), 5.0);
  // The peer restarted: its counter starts again. A new boot is believed from its third message
  // on (lcm_admission.h); until then the current incarnation still counts.
  send(200, 1, 1.0);
  send(200, 2, 2.0);
  send(100, 6, 6.0);  // the current incarnation still speaks: taken
  send(200, 3, 3.0);  // the restart is confirmed
  send(100, 7, 7.0);  // a late message of the old incarnation
  tb->Poll(inbox);
  ASSERT_EQ(inbox.separators.size(), 2u);  // newest per sender and chunk
  EXPECT_EQ(inbox.separators[1].values(0, 0), 3.0);
  EXPECT_GT(inbox.separators[1].sequence, inbox.separators[0].sequence) << "delivered sequences keep increasing";
  EXPECT_EQ(tb->counters().stale, 3u);
  EXPECT_EQ(tb->counters().unconfirmed, 2u);
}

/// Agents of data/sim3_small on one memq bus; every endpoint drops, duplicates and reorders.
TEST(LcmTransport, AgentsConvergeUnderLossDuplicationAndReordering) {
  const PoseGraph graph = ReadG2o(testing::DataPath("sim3_small/graph.g2o"));
  const double f_star = SolveCertified(graph, CertifyOptions{}).f_star;
  const Partition partition = PartitionGraph(graph, 0);
  const int n = partition.num_robots;
  lcm::LCM bus("memq://");
  std::vector<RobotView> views;
  for (int a = 0; a < n; ++a) views.push_back(MakeRobotView(graph, partition, a));
  std::mt19937 rng(1);
  const Matrix lift = RandomLift(5, 3, rng);
  AgentOptions ao;
  ao.step.step = 0.2;
  ao.grad_tol = 1e-4;
  std::vector<std::unique_ptr<Agent>> agents;
  std::vector<std::unique_ptr<LcmTransport>> transports;
  for (int a = 0; a < n; ++a) {
    LcmTransportOptions o = Endpoint(a, n, views[static_cast<std::size_t>(a)].neighbours);
    o.drop_rate = 0.3;
    o.duplicate_rate = 0.2;
    o.reorder_rate = 0.3;
    o.seed = 11 + static_cast<std::uint64_t>(a);
    transports.push_back(Make(bus, o));
    agents.push_back(std::make_unique<Agent>(views[static_cast<std::size_t>(a)], n, ao, lift));
    std::string error;
    ASSERT_TRUE(agents.back()->Initialize(nullptr, &error)) << error;
  }
  bool all_done = false;
  for (int tick = 0; tick < 20000 && !all_done; ++tick) {
    all_done = true;
    for (int a = 0; a < n; ++a) {
      Agent& agent = *agents[static_cast<std::size_t>(a)];
      LcmTransport& t = *transports[static_cast<std::size_t>(a)];
      t.Poll(agent);
      if (!agent.aligned()) agent.TryAlign();
      agent.PublishSeparators(t, t.Now(), 0);
      if (tick % 5 == 0) agent.PublishStatus(t, t.Now());
      if (agent.ready() && !agent.done()) agent.Update(t.Now(), 0);
      all_done = all_done && agent.done();
    }
  }
  EXPECT_TRUE(all_done) << "the team did not conclude convergence";
  Matrix X(5, 4 * static_cast<Index>(graph.num_poses()));
  Matrix X_a;
  for (int a = 0; a < n; ++a) {
    agents[static_cast<std::size_t>(a)]->CopyState(&X_a);
    const auto& own = views[static_cast<std::size_t>(a)].own_poses;
    for (std::size_t k = 0; k < own.size(); ++k) X.middleCols(static_cast<Index>(own[k]) * 4, 4) = X_a.middleCols(static_cast<Index>(k) * 4, 4);
  }
  const double cost = MleCost(graph, RoundWithAnchor(X, 3, static_cast<Index>(partition.poses_of_robot[0][0])));
  EXPECT_LT(cost - f_star, 1e-4 * f_star) << "cost " << cost << " vs f* " << f_star;
  std::uint64_t drops = 0, duplicates = 0, stale = 0;
  for (const auto& t : transports) {
    drops += t->counters().injected_drops;
    duplicates += t->counters().injected_duplicates;
    stale += t->counters().stale;
  }
  EXPECT_GT(drops, 100u);
  EXPECT_GT(duplicates, 50u);
  EXPECT_GT(stale, duplicates / 2) << "duplicates and reordered messages must be recognised as stale";
}

}  // namespace
}  // namespace asapp
