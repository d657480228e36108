// Agents driven by hand (hand_team.h): the termination test with a silent peer, with updates on
// stale separators, or a peer that announces done; idle updates and the message counters.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "asapp/agent/agent.h"
#include "hand_team.h"

// In asapp::testing, with the hand team (hand_team.h).
namespace asapp::testing {
namespace {


TEST(AgentTermination, SilentPeerIsLeftOutAfterItsTimeout) {
  constexpr double kDt = 1e-3;           // one update per virtual millisecond
  constexpr int kStatusEvery = 20;       // a termination check every 20 ms
  constexpr double kSilenceAt = 0.05;
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready() && team.agent(1).ready());
  // Both robots optimise and talk until robot 1 falls silent (and deaf).
  int step = 0;
  double t = 0.0, last_heard = -1.0;
  for (; t < kSilenceAt; t = ++step * kDt) {
    for (int a = 0; a < 2; ++a) {
      team.agent(a).Update(t, 0);
      team.agent(a).PublishSeparators(team.wire(a), t, 0);
      if (step % kStatusEvery == 0) team.agent(a).PublishStatus(team.wire(a), t);
    }
    if (step % kStatusEvery == 0) last_heard = t;  // robot 0 takes robot 1's status at its clock t
    team.Deliver(0);
    team.Deliver(1);
  }
  ASSERT_GT(team.agent(1).last_gradnorm(), TerminationOptions().grad_tol) << "robot 1 must fall silent unconverged";
  const SeparatorMessage last_separators = [&] {
    team.agent(1).PublishSeparators(team.wire(1), t, 0);
    SeparatorMessage m = team.wire(1).separators.back();
    team.wire(1).separators.clear();
    return m;
  }();
  const std::uint64_t updates_at_silence = team.agent(0).telemetry().updates;
  Matrix X_at_silence;
  team.agent(0).CopyState(&X_at_silence);

  double converged_at = -1.0, done_at = -1.0, smallest_gradnorm = team.agent(0).last_gradnorm();
  for (; t < last_heard + 3.0 * TerminationOptions().peer_timeout && done_at < 0.0; t = ++step * kDt) {
    team.agent(0).Update(t, 0);
    smallest_gradnorm = std::min(smallest_gradnorm, team.agent(0).last_gradnorm());
    if (converged_at < 0.0 && team.agent(0).last_gradnorm() < TerminationOptions().grad_tol) converged_at = t;
    if (step % kStatusEvery == 0) {
      team.agent(0).PublishStatus(team.wire(0), t);
      if (team.agent(0).done()) done_at = t;
    }
    team.wire(0).separators.clear();
    team.wire(0).statuses.clear();  // robot 1 hears nothing
  }
  ASSERT_GT(converged_at, 0.0) << "robot 0 never reached grad_tol on its last separators; smallest local gradnorm "
                                << smallest_gradnorm;
  ASSERT_GT(done_at, 0.0) << "robot 0 never concluded termination without its silent peer";
  ::testing::Test::RecordProperty("last_heard_s", std::to_string(last_heard));
  ::testing::Test::RecordProperty("converged_at_s", std::to_string(converged_at));
  ::testing::Test::RecordProperty("done_at_s", std::to_string(done_at));
  EXPECT_LT(converged_at, last_heard + TerminationOptions().peer_timeout)
      << "robot 0 must converge while it still waits for robot 1, or the timeout is not what ends the run";
  EXPECT_GT(done_at, last_heard + TerminationOptions().peer_timeout) << "left the peer out too early";
  EXPECT_LE(done_at, last_heard + TerminationOptions().peer_timeout + (TerminationOptions().convergence_checks + 1) *
                                                                           kStatusEvery * kDt + 1e-9);
  // It kept optimising, on robot 1's last separators.
  EXPECT_GT(team.agent(0).telemetry().updates, updates_at_silence);
  Matrix X_end;
  team.agent(0).CopyState(&X_end);
  EXPECT_GT((X_end - X_at_silence).norm(), 0.0);
  const LocalProblem& local = team.agent(0).problem();
  Matrix Xhat(kRank, 4 * local.num_neighbour_poses());
  for (Index k = 0; k < local.num_neighbour_poses(); ++k) {
    const auto it = std::find(last_separators.poses.begin(), last_separators.poses.end(), local.neighbour_poses()[k]);
    ASSERT_NE(it, last_separators.poses.end());
    Xhat.middleCols(4 * k, 4) = last_separators.values.middleCols(4 * (it - last_separators.poses.begin()), 4);
  }
  EXPECT_LT(local.RiemannianGradient(X_end, Xhat).norm(), TerminationOptions().grad_tol);
  EXPECT_FALSE(team.agent(1).done());
}

TEST(AgentTermination, ManyUpdatesOnStaleSeparatorsDoNotPassTheTest) {
  // Rounds of a long comm-period: 200 updates per robot on the same neighbour values, then one
  // exchange. The last local gradnorm of each round falls below grad_tol (the local problem is
  // solved), but the team is far from converged: the status must carry the gradnorm of the first
  // update after the exchange, and nobody may stop while that is above grad_tol.
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready() && team.agent(1).ready());
  bool last_fell_below = false;
  double t = 0.0;
  for (int round = 0; round < 3; ++round) {
    double first = 0.0;
    for (int k = 0; k < 200; ++k) {
      t += 1e-3;
      for (int a = 0; a < 2; ++a) team.agent(a).Update(t, 0);
      if (k == 0) first = team.agent(0).last_gradnorm();
      if (k % 20 == 19)
        for (int a = 0; a < 2; ++a) {
          team.agent(a).PublishStatus(team.wire(a), t);
          team.wire(a).separators.clear();
        }
      for (int a = 0; a < 2; ++a) team.Deliver(a);  // statuses only: separators wait for the exchange
    }
    ASSERT_GT(first, 10.0 * TerminationOptions().grad_tol) << "the scenario must start each round far from converged";
    last_fell_below = last_fell_below || team.agent(0).last_gradnorm() < TerminationOptions().grad_tol;
    EXPECT_EQ(team.agent(0).fresh_gradnorm(), first) << "round " << round;
    EXPECT_FALSE(team.agent(0).done() || team.agent(1).done()) << "stopped on stale values in round " << round;
    for (int a = 0; a < 2; ++a) {
      team.agent(a).PublishSeparators(team.wire(a), t, 0);
      team.agent(a).PublishStatus(team.wire(a), t);
      EXPECT_GE(team.wire(a).statuses.back().gradnorm, team.agent(a).fresh_gradnorm());
    }
    team.Deliver(0);
    team.Deliver(1);
  }
  EXPECT_TRUE(last_fell_below) << "the local problem should be solved within a round, or the test shows nothing";
}

TEST(AgentIdle, CountsUpdatesThatFoundNoNewNeighbourValues) {
  // The rate-0 loop idles on this count; it must reset when a neighbour's values change.
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready());
  team.agent(0).Update(1.0, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 0) << "first update: values just arrived";
  team.agent(0).Update(1.1, 0);
  team.agent(0).Update(1.2, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 2);
  EXPECT_EQ(team.agent(0).updates_on_current_values(), 3) << "nothing new: the next update reads the same values";
  team.agent(1).Update(1.3, 0);
  team.agent(1).PublishSeparators(team.wire(1), 1.3, 0);
  team.Deliver(1);
  EXPECT_EQ(team.agent(0).updates_on_current_values(), 0) << "new values wait for the next update";
  team.agent(0).Update(1.4, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 0) << "robot 1 moved and published";
  team.agent(0).Update(1.5, 0);
  EXPECT_EQ(team.agent(0).updates_on_same_values(), 1);
}

TEST(AgentTermination, PeerAnnouncingDoneEndsTheRun) {
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  ASSERT_TRUE(team.agent(0).ready());
  StatusMessage s;
  s.robot = 1;
  s.sequence = 5;
  s.send_time = 0.1;
  s.ready = true;
  s.gradnorm = 1.0;
  // Robot 0 hears robot 1's status `sequence` (done or not), then runs its own status step.
  auto hear = [&](std::uint64_t sequence, bool done, double now) {
    StatusMessage m = s;
    m.sequence = sequence;
    m.done = done;
    team.agent(0).OnStatus(m);
    team.agent(0).PublishStatus(team.wire(0), now);
  };
  hear(5, false, 0.1);
  EXPECT_FALSE(team.agent(0).done());
  hear(3, true, 0.12);  // a reordered, older record saying done is ignored
  EXPECT_FALSE(team.agent(0).done());
  hear(6, true, 0.14);
  EXPECT_FALSE(team.agent(0).done()) << "one done status (maybe forged) must not end the run";
  hear(7, true, 0.16);  // the sender's next status confirms it
  EXPECT_TRUE(team.agent(0).done());
  EXPECT_TRUE(team.wire(0).statuses.back().done) << "the robot passes the announcement on";
  // Robot 0's own gradnorm never passed: only the announcement ended it.
  EXPECT_FALSE(team.agent(0).last_gradnorm() < TerminationOptions().grad_tol);
}

TEST(AgentTelemetry, CountsMessagesAndBytesBothWays) {
  PairFixture f(TerminationOptions());
  HandTeam& team = f.team;
  team.InitializeAll();
  team.AlignByRounds();
  const AgentTelemetry before0 = team.agent(0).telemetry(), before1 = team.agent(1).telemetry();
  constexpr int kRounds = 7;
  std::size_t separator_bytes = 0, status_bytes = 0;
  for (int k = 0; k < kRounds; ++k) {
    const double t = 0.01 * (k + 1);
    team.agent(1).Update(t, 0);
    team.agent(1).PublishSeparators(team.wire(1), t, 0);
    team.agent(1).PublishStatus(team.wire(1), t);
    separator_bytes += team.wire(1).separators.back().ByteSize();
    status_bytes += team.wire(1).statuses.back().ByteSize();
    for (const SeparatorMessage& m : team.wire(1).separators) {
      EXPECT_EQ(std::vector<std::size_t>(m.poses.begin(), m.poses.end()), team.views[1].separators)
          << "only separator poses leave a robot";
    }
    team.Deliver(1);
  }
  const AgentTelemetry& t0 = team.agent(0).telemetry();
  const AgentTelemetry& t1 = team.agent(1).telemetry();
  EXPECT_EQ(t0.messages_received - before0.messages_received, 2u * kRounds);
  EXPECT_EQ(t0.bytes_received - before0.bytes_received, separator_bytes + status_bytes);
  EXPECT_EQ(t1.messages_sent - before1.messages_sent, 2u * kRounds);
  EXPECT_EQ(t1.bytes_sent - before1.bytes_sent, separator_bytes * team.views[1].neighbours.size() + status_bytes);
  EXPECT_EQ(t1.updates - before1.updates, static_cast<std::uint64_t>(kRounds));
  EXPECT_EQ(t0.messages_rejected, 0u);
  // A malformed message is counted as received and as rejected.
  SeparatorMessage bad;
  bad.robot = 1;
  bad.d = 7;
  team.agent(0).OnSeparators(bad);
  EXPECT_EQ(team.agent(0).telemetry().messages_rejected, 1u);
  EXPECT_EQ(team.agent(0).telemetry().messages_received - before0.messages_received, 2u * kRounds + 1);
}

TEST(AgentTelemetry, UnalignedRobotPublishesNothing) {
  const ExactScenario s = MakeExactScenario(3);
  HandTeam team(s.graph, PartitionGraph(s.graph, 0), AgentOptions{}, 11);
  team.InitializeAll();
  team.agent(2).PublishSeparators(team.wire(2), 0.0, 0);
  EXPECT_TRUE(team.wire(2).separators.empty()) << "a robot outside the team frame must not publish";
  EXPECT_EQ(team.agent(2).telemetry().messages_sent, 0u);
}

}  // namespace
}  // namespace asapp::testing
