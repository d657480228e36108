// RobustWeights, one robot's side of the asynchronous GNC-TLS: the owner rule and candidates, the
// validation of a neighbour's published weights, and the stage schedule against the closed-form
// TLS weights (solver/tls_weights.h) at a known point.
#include "asapp/agent/robust_weights.h"

#include <gtest/gtest.h>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/partition.h"
#include "asapp/solver/tls_weights.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

struct Survey {
  PoseGraph graph = testing::CalibratedSurvey2D(30, 10, 3);
  Partition partition = PartitionContiguous(30, 3);
  RobustOptions options;
  Survey() { options.enabled = true; }
  RobotView View(int a) const { return MakeRobotView(graph, partition, a); }
};

TEST(RobustWeights, OwnerIsTheLowerRobotAndOdometryIsTrusted) {
  Survey s;
  for (int a = 0; a < 3; ++a) {
    const RobotView v = s.View(a);
    const RobustWeights w(v, s.options);
    const std::size_t np = v.private_edges.size();
    ASSERT_EQ(w.weights().size(), np + v.shared_edges.size());
    for (std::size_t e = 0; e < w.weights().size(); ++e) {
      const RelativeMeasurement& m = e < np ? v.private_edges[e] : v.shared_edges[e - np];
      const int lower = std::min(s.partition.robot_of_pose[m.i], s.partition.robot_of_pose[m.j]);
      EXPECT_EQ(w.owners()[e], lower);
      const bool odometry = m.i + 1 == m.j || m.j + 1 == m.i;
      EXPECT_EQ(w.candidate(e), !odometry);
      EXPECT_EQ(w.weights()[e], 1.0);
    }
  }
}

TEST(RobustWeights, ARobotWithNothingToReweighReportsAtOnce) {
  // A chain of odometry only: no candidates anywhere. Its peers wait for every robot's plain-stage
  // maximum before mu0, so it must be known from the start (a run once waited forever for it).
  Measurements ms;
  for (std::size_t k = 0; k + 1 < 6; ++k) {
    RelativeMeasurement m;
    m.i = k;
    m.j = k + 1;
    m.R = Matrix::Identity(2, 2);
    m.t = Vector::Zero(2);
    m.t(0) = 1.0;
    ms.push_back(m);
  }
  const PoseGraph chain(2, {0, 1, 2, 3, 4, 5}, ms);
  const Partition partition = PartitionContiguous(6, 2);
  RobustOptions options;
  options.enabled = true;
  for (int a = 0; a < 2; ++a) {
    const RobustWeights w(MakeRobotView(chain, partition, a), options);
    EXPECT_TRUE(w.settled());
    EXPECT_EQ(w.plain_max_r2(), 0.0);
  }
}

TEST(RobustWeights, TakesOnlyTheOwnersWeightsForItsOwnEdges) {
  Survey s;
  const RobotView v1 = s.View(1);
  RobustWeights w1(v1, s.options);
  // Find a candidate shared edge of robot 1 with robot 0 (owner 0) and one with robot 2 (owner 1).
  const std::size_t np = v1.private_edges.size();
  std::optional<std::size_t> from0, to2;
  for (std::size_t k = 0; k < v1.shared_edges.size(); ++k) {
    if (!w1.candidate(np + k)) continue;
    if (w1.owners()[np + k] == 0 && !from0) from0 = k;
    if (w1.owners()[np + k] == 1 && !to2) to2 = k;
  }
  ASSERT_TRUE(from0 && to2) << "the survey graph has closures across both boundaries";
  const RelativeMeasurement& a = v1.shared_edges[*from0];
  const RelativeMeasurement& b = v1.shared_edges[*to2];
  EXPECT_TRUE(w1.OnWeights(0, {{a.i, a.j, 0.25}}));
  EXPECT_TRUE(w1.TakeChange());
  EXPECT_EQ(w1.weights()[np + *from0], 0.25);
  EXPECT_TRUE(w1.OnWeights(0, {{a.i, a.j, 0.25}}));
  EXPECT_FALSE(w1.TakeChange()) << "the same weight again is no change";
  EXPECT_FALSE(w1.OnWeights(2, {{b.i, b.j, 0.0}})) << "robot 2 does not own an edge with robot 1";
  EXPECT_FALSE(w1.OnWeights(0, {{a.i, a.j, 1.5}})) << "weights live in [0, 1]";
  EXPECT_FALSE(w1.OnWeights(0, {{a.i, a.j, std::nan("")}}));
  EXPECT_FALSE(w1.OnWeights(0, {{a.i, a.j, 0.5}, {a.i, a.j, 0.5}})) << "a second (i, j) entry needs a second edge";
  EXPECT_EQ(w1.weights()[np + *from0], 0.25) << "a rejected message changes nothing";
  const std::size_t own = v1.own_poses.front();
  EXPECT_FALSE(w1.OnWeights(0, {{own, own + 5, 0.0}})) << "no such shared edge";
  EXPECT_TRUE(w1.OnWeights(0, {{100000, 100001, 0.0}})) << "an edge between other robots is not this robot's business";
  std::vector<EdgeWeight> published;
  w1.FillMessage(&published);
  for (const EdgeWeight& e : published) EXPECT_EQ(e.weight, 1.0);
  EXPECT_FALSE(published.empty()) << "robot 1 owns its candidate edges with robot 2";
}

TEST(RobustWeights, StagesFollowTheClosedFormWeights) {
  Survey s;
  s.options.min_stage_updates = 3;
  const RobotView v = s.View(0);
  RobustWeights w(v, s.options);
  ASSERT_FALSE(w.settled());
  // A point that fits no closure: the rotations of the lift of identity poses against noisy
  // measurements of a survey (every closure has a large residual).
  const Index b = 3;
  Matrix X_a = Matrix::Zero(2, b * static_cast<Index>(v.own_poses.size()));
  for (Index k = 0; k < static_cast<Index>(v.own_poses.size()); ++k) X_a.block(0, k * b, 2, 2).setIdentity();
  Matrix Xhat = Matrix::Zero(2, b * static_cast<Index>(v.neighbour_poses.size()));
  for (Index k = 0; k < static_cast<Index>(v.neighbour_poses.size()); ++k) Xhat.block(0, k * b, 2, 2).setIdentity();
  TeamResiduals waiting;
  waiting.all_reported = false;
  for (int k = 0; k < 5; ++k) EXPECT_FALSE(w.AfterUpdate(0.0, X_a, Xhat, waiting));
  EXPECT_EQ(w.stage(), 0) << "mu0 is the team's: the plain stage waits for the peers' maxima";
  EXPECT_GT(w.plain_max_r2(), w.threshold_sq());
  TeamResiduals team;
  team.max_r2 = 10.0 * w.plain_max_r2();
  EXPECT_TRUE(w.AfterUpdate(0.0, X_a, Xhat, team));
  EXPECT_EQ(w.stage(), 1);
  const double mu0 = InitialMu(team.max_r2, w.threshold_sq());
  EXPECT_DOUBLE_EQ(w.mu(), mu0);
  // Every owned candidate's weight is the closed form at its residual.
  const std::size_t np = v.private_edges.size();
  for (std::size_t e = 0; e < w.weights().size(); ++e) {
    if (!w.candidate(e) || w.owners()[e] != 0) {
      EXPECT_EQ(w.weights()[e], 1.0);
      continue;
    }
    const RelativeMeasurement& m = e < np ? v.private_edges[e] : v.shared_edges[e - np];
    EXPECT_DOUBLE_EQ(w.weights()[e], TlsWeight(m.kappa * 4.0 * (1.0 - std::cos(std::atan2(m.R(1, 0), m.R(0, 0)))) +
                                                   m.tau * m.t.squaredNorm(),
                                               w.threshold_sq(), mu0))
        << e;
  }
  // The next stage multiplies mu by mu_factor; a stage ends only after min_stage_updates updates
  // and while a neighbour still reports a large gradnorm it does not end early.
  TeamResiduals busy = team;
  busy.neighbour_gradnorm = 1e9;
  for (int k = 0; k < 2; ++k) w.AfterUpdate(0.0, X_a, Xhat, busy);
  EXPECT_EQ(w.stage(), 1);
  for (int k = 0; k < 3; ++k) w.AfterUpdate(0.0, X_a, Xhat, team);
  EXPECT_EQ(w.stage(), 2);
  EXPECT_DOUBLE_EQ(w.mu(), mu0 * s.options.mu_factor);
  // At these fixed residuals mu grows until the weights are binary; the robot then settles with
  // each weight rounded to exactly 0 or 1, the TLS indicator of r2 < cbar2.
  for (int k = 0; k < 3 * s.options.max_stages && !w.settled(); ++k) w.AfterUpdate(0.0, X_a, Xhat, team);
  ASSERT_TRUE(w.settled());
  EXPECT_LT(w.stage(), s.options.max_stages) << "settled by binary weights, not by the stage cap";
  std::size_t rejected = 0;
  for (std::size_t e = 0; e < w.weights().size(); ++e) {
    if (!w.candidate(e) || w.owners()[e] != 0) continue;
    const RelativeMeasurement& m = e < np ? v.private_edges[e] : v.shared_edges[e - np];
    const double r2 = m.kappa * 4.0 * (1.0 - std::cos(std::atan2(m.R(1, 0), m.R(0, 0)))) + m.tau * m.t.squaredNorm();
    EXPECT_EQ(w.weights()[e], r2 < w.threshold_sq() ? 1.0 : 0.0) << e;
    rejected += w.weights()[e] == 0.0 ? 1 : 0;
  }
  EXPECT_EQ(rejected, w.rejected_owned());
  EXPECT_GT(rejected, 0u);
}

// The plain stage's exit is the team's: a robot whose own residuals are all inside the threshold
// waits for its peers' maxima, settles with every weight 1 only when the team's largest r2 is
// inside too, and otherwise goes on to stage 1 at the team's mu0 like the others.
TEST(RobustWeights, APlainStageSettlesOnlyWithTheWholeTeamInsideTheThreshold) {
  Survey s;
  s.options.min_stage_updates = 1;
  s.options.threshold_sq = 1e12;  // above every own residual at the identity point below
  const RobotView v = s.View(0);
  const Index b = 3;
  Matrix X_a = Matrix::Zero(2, b * static_cast<Index>(v.own_poses.size()));
  for (Index k = 0; k < static_cast<Index>(v.own_poses.size()); ++k) X_a.block(0, k * b, 2, 2).setIdentity();
  Matrix Xhat = Matrix::Zero(2, b * static_cast<Index>(v.neighbour_poses.size()));
  for (Index k = 0; k < static_cast<Index>(v.neighbour_poses.size()); ++k) Xhat.block(0, k * b, 2, 2).setIdentity();

  RobustWeights alone(v, s.options);
  TeamResiduals waiting;
  waiting.all_reported = false;
  for (int k = 0; k < 3; ++k) alone.AfterUpdate(0.0, X_a, Xhat, waiting);
  EXPECT_FALSE(alone.settled()) << "its own residuals are small, but the peers have not reported";
  EXPECT_EQ(alone.stage(), 0);
  EXPECT_GT(alone.plain_max_r2(), 0.0);
  EXPECT_LE(alone.plain_max_r2(), alone.threshold_sq());
  TeamResiduals clean;
  clean.max_r2 = 0.5 * s.options.threshold_sq;
  alone.AfterUpdate(0.0, X_a, Xhat, clean);
  EXPECT_TRUE(alone.settled());
  EXPECT_EQ(alone.stage(), 0);
  EXPECT_EQ(alone.rejected_owned(), 0u);

  RobustWeights member(v, s.options);
  TeamResiduals dirty;
  dirty.max_r2 = 10.0 * s.options.threshold_sq;
  member.AfterUpdate(0.0, X_a, Xhat, dirty);
  EXPECT_FALSE(member.settled()) << "a peer's residual is outside: the team's stages run here too";
  EXPECT_EQ(member.stage(), 1);
  EXPECT_DOUBLE_EQ(member.mu(), InitialMu(dirty.max_r2, s.options.threshold_sq));
}

}  // namespace
}  // namespace asapp
