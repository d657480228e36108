// One robot's side of the asynchronous GNC-TLS (see asapp/agent/robust_weights.h).
#include "asapp/agent/robust_weights.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "asapp/common/check.h"
#include "asapp/graph/odometry.h"
#include "asapp/solver/tls_weights.h"

namespace asapp {

bool RobustOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(threshold_sq >= 0.0) || !std::isfinite(threshold_sq)) return fail("robust threshold_sq must be finite and >= 0");
  if (!(confidence > 0.0 && confidence < 1.0)) return fail("robust confidence must be in (0, 1)");
  if (!(mu_factor > 1.0) || !std::isfinite(mu_factor)) return fail("robust mu_factor must be > 1");
  if (!(weight_tolerance > 0.0 && weight_tolerance < 0.5)) return fail("robust weight_tolerance must be in (0, 0.5)");
  if (!(weight_floor > 0.0 && weight_floor < weight_tolerance)) return fail("robust weight_floor must be in (0, weight_tolerance)");
  if (min_stage_updates < 1 || max_stage_updates < min_stage_updates) return fail("robust stage update bounds must satisfy 1 <= min <= max");
  if (!(stage_relative_decrease > 0.0 && stage_relative_decrease < 1.0)) return fail("robust stage_relative_decrease must be in (0, 1)");
  if (!(stage_gradnorm >= 0.0)) return fail("robust stage_gradnorm must be >= 0");
  if (max_stages < 1) return fail("robust max_stages must be >= 1");
  return true;
}

RobustWeights::RobustWeights(const RobotView& view, const RobustOptions& options) : view_(view), options_(options) {
  const std::size_t np = view.private_edges.size(), n = np + view.shared_edges.size();
  weights_.assign(n, 1.0);
  owner_.assign(n, view.robot);
  candidate_.assign(n, false);
  for (std::size_t e = 0; e < n; ++e) {
    const RelativeMeasurement& m = Edge(e);
    bool same_robot = true;  // both ends in one robot's trajectory
    if (e >= np) {
      const bool own_i = std::binary_search(view.own_poses.begin(), view.own_poses.end(), m.i);
      const std::size_t other = own_i ? m.j : m.i;
      const auto it = std::lower_bound(view.neighbour_poses.begin(), view.neighbour_poses.end(), other);
      ASAPP_CHECK(it != view.neighbour_poses.end() && *it == other) << "shared edge without a neighbour pose";
      const int other_robot = view.neighbour_pose_owner[static_cast<std::size_t>(it - view.neighbour_poses.begin())];
      owner_[e] = std::min(view.robot, other_robot);
      same_robot = !options.symbol_keys;  // with symbol keys a shared edge joins two robots' letters
    }
    candidate_[e] = options.enabled && (options.robust_odometry || !IsOdometryPair(m.i, m.j, same_robot));
    if (e >= np) shared_by_pair_.Add(m.i, m.j, e);
    if (candidate_[e] && owner_[e] == view.robot) owned_candidates_.push_back(e);
  }
  std::size_t seen = 0;
  for (bool c : candidate_) seen += c ? 1 : 0;
  const std::size_t m = options.team_candidates > 0 ? options.team_candidates : seen;
  threshold_sq_ = options.threshold_sq > 0.0 ? options.threshold_sq : DefaultTlsThresholdSq(view.dim, options.confidence, m);
  settled_ = !options.enabled || owned_candidates_.empty();
  // Nothing to reweigh: its plain-stage maximum is known at once (peers wait for it before mu0).
  if (options.enabled && owned_candidates_.empty()) plain_max_r2_ = 0.0;
}

const RelativeMeasurement& RobustWeights::Edge(std::size_t e) const {
  const std::size_t np = view_.private_edges.size();
  return e < np ? view_.private_edges[e] : view_.shared_edges[e - np];
}

RobotView RobustWeights::WeightedView() const {
  RobotView v = view_;
  const std::size_t np = v.private_edges.size();
  for (std::size_t e = 0; e < weights_.size(); ++e) {
    RelativeMeasurement& m = e < np ? v.private_edges[e] : v.shared_edges[e - np];
    const double w = std::max(weights_[e], options_.weight_floor);
    m.kappa *= w;
    m.tau *= w;
  }
  return v;
}

bool RobustWeights::TakeChange() {
  const bool c = changed_;
  changed_ = false;
  return c;
}

Index RobustWeights::LocalBlock(std::size_t pose) const {
  const auto& own = view_.own_poses;
  const auto it = std::lower_bound(own.begin(), own.end(), pose);
  if (it != own.end() && *it == pose) return static_cast<Index>(it - own.begin());
  const auto& nbr = view_.neighbour_poses;
  const auto jt = std::lower_bound(nbr.begin(), nbr.end(), pose);
  ASAPP_CHECK(jt != nbr.end() && *jt == pose) << "pose " << pose << " is neither own nor a neighbour's";
  return static_cast<Index>(own.size()) + static_cast<Index>(jt - nbr.begin());
}

bool RobustWeights::AfterUpdate(double gradnorm, const Matrix& X_a, const Matrix& Xhat, const TeamResiduals& team) {
  if (settled_) return false;
  if (++stage_updates_ == 1) stage_first_gradnorm_ = gradnorm;
  const double target = std::max(options_.stage_gradnorm, options_.stage_relative_decrease * stage_first_gradnorm_);
  // No robot runs a stage ahead of a peer that is still reweighing: its weights would be decided
  // on a solution that the peer's undecided outliers still pull (measured: precision 0.81-0.93 and
  // kept outliers on CSAIL with 10-30% planted; see docs/DESIGN.md "Asynchronous GNC").
  if (stage_ > team.min_open_stage) return false;
  const bool due = stage_updates_ >= options_.min_stage_updates &&
                   ((gradnorm <= target && team.neighbour_gradnorm <= target) ||
                    stage_updates_ >= options_.max_stage_updates);
  if (!due) return false;
  bool weights_changed = false;
  if (!EndStage(X_a, Xhat, team, &weights_changed)) stage_updates_ = options_.min_stage_updates;  // look again next update
  changed_ = changed_ || weights_changed;
  return weights_changed;
}

std::vector<double> RobustWeights::OwnedResidualsSq(const Matrix& X_a, const Matrix& Xhat) const {
  const int d = view_.dim;
  const Index b = d + 1, n_own = static_cast<Index>(view_.own_poses.size());
  auto block = [&](Index k) { return k < n_own ? X_a.middleCols(k * b, b) : Xhat.middleCols((k - n_own) * b, b); };
  std::vector<double> r2(owned_candidates_.size());
  for (std::size_t k = 0; k < owned_candidates_.size(); ++k) {
    const RelativeMeasurement& m = Edge(owned_candidates_[k]);
    const auto Xi = block(LocalBlock(m.i));
    const auto Xj = block(LocalBlock(m.j));
    const Matrix dR = Xj.leftCols(d) - Xi.leftCols(d) * m.R;
    const Vector dt = Xj.col(d) - Xi.col(d) - Xi.leftCols(d) * m.t;
    r2[k] = m.kappa * dR.squaredNorm() + m.tau * dt.squaredNorm();
  }
  return r2;
}

std::vector<double> RobustWeights::KeptResidualsSq(const Matrix& X_a, const Matrix& Xhat) const {
  const std::vector<double> r2 = OwnedResidualsSq(X_a, Xhat);
  std::vector<double> kept;
  for (std::size_t k = 0; k < owned_candidates_.size(); ++k)
    if (weights_[owned_candidates_[k]] >= 0.5) kept.push_back(r2[k]);
  return kept;
}

void RobustWeights::Restart(double threshold_sq) {
  if (!options_.enabled) return;
  threshold_sq_ = threshold_sq;
  for (std::size_t e = 0; e < weights_.size(); ++e) {
    if (candidate_[e] && weights_[e] != 1.0) changed_ = true;
    if (candidate_[e]) weights_[e] = 1.0;
  }
  stage_ = 0;
  stage_updates_ = 0;
  mu_ = 0.0;
  binary_ = false;
  settled_ = owned_candidates_.empty();
  plain_max_r2_ = owned_candidates_.empty() ? 0.0 : -1.0;
}

bool RobustWeights::EndStage(const Matrix& X_a, const Matrix& Xhat, const TeamResiduals& team, bool* weights_changed) {
  const std::vector<double> r2 = OwnedResidualsSq(X_a, Xhat);
  double max_r2 = 0.0;
  for (double x : r2) max_r2 = std::max(max_r2, x);
  if (stage_ == 0) {
    plain_max_r2_ = max_r2;
    // Both the clean-team test and mu0 are the team's: wait (optimising) for the peers' maxima.
    // A robot whose own residuals are inside the threshold must not settle alone: they are
    // measured at a solution its peers' outliers still bend, and an outlier of its own can hide
    // there (measured: CSAIL 30% planted, seed 2, 5 robots: robot 4 settled at its plain stage
    // with a planted closure at r2 < cbar2, kept it for good, and robot 0 lost two inliers).
    if (!team.all_reported) return false;
    const double team_max = std::max(max_r2, team.max_r2);
    if (team_max <= threshold_sq_) {
      settled_ = true;  // every residual of the team in the quadratic part of TLS: weights stay 1
      stage_updates_ = 0;
      return true;
    }
    mu_ = InitialMu(team_max, threshold_sq_);
  } else {
    std::vector<double> used;
    for (std::size_t e : owned_candidates_) used.push_back(weights_[e]);
    const bool binary = WeightsAreBinary(used, options_.weight_tolerance);
    binary_ = binary;
    if ((binary && team.peers_binary) || stage_ >= options_.max_stages) {
      settled_ = true;
      stage_updates_ = 0;
      if (binary) {
        for (std::size_t e : owned_candidates_) {
          const double rounded = weights_[e] >= 0.5 ? 1.0 : 0.0;
          if (rounded != weights_[e]) *weights_changed = true;
          weights_[e] = rounded;
        }
      }
      return true;
    }
    mu_ *= options_.mu_factor;
  }
  stage_updates_ = 0;
  ++stage_;
  for (std::size_t k = 0; k < owned_candidates_.size(); ++k) {
    double& w = weights_[owned_candidates_[k]];
    const double next = TlsWeight(r2[k], threshold_sq_, mu_);
    if (next != w) *weights_changed = true;
    w = next;
  }
  return true;
}

void RobustWeights::FillMessage(std::vector<EdgeWeight>* out) const {
  out->clear();
  const std::size_t np = view_.private_edges.size();
  for (std::size_t e = np; e < weights_.size(); ++e)
    if (owner_[e] == view_.robot && candidate_[e]) out->push_back({Edge(e).i, Edge(e).j, weights_[e]});
}

void RobustWeights::ReportWeights(std::vector<EdgeWeight>* owned, std::vector<EdgeWeight>* held) const {
  owned->clear();
  held->clear();
  for (std::size_t e = 0; e < weights_.size(); ++e) {
    if (!candidate_[e]) continue;
    (owner_[e] == view_.robot ? owned : held)->push_back({Edge(e).i, Edge(e).j, weights_[e]});
  }
}

bool RobustWeights::OnWeights(int sender, const std::vector<EdgeWeight>& entries) {
  if (!options_.enabled || entries.empty()) return true;
  const auto& own = view_.own_poses;
  auto is_own = [&](std::uint64_t p) { return std::binary_search(own.begin(), own.end(), static_cast<std::size_t>(p)); };
  PairEdges::Cursor mentions(shared_by_pair_);
  std::vector<std::pair<std::size_t, double>> updates;
  for (const EdgeWeight& w : entries) {
    if (!is_own(w.i) && !is_own(w.j)) continue;  // an edge between the sender and another robot
    if (!(w.weight >= 0.0 && w.weight <= 1.0)) return false;
    const std::optional<std::size_t> edge = mentions.Next(w.i, w.j);
    if (!edge) return false;  // no such edge with this robot
    const std::size_t e = *edge;
    if (owner_[e] != sender || sender == view_.robot || !candidate_[e]) return false;  // not the sender's to set
    updates.emplace_back(e, w.weight);
  }
  for (const auto& [e, w] : updates) {
    if (weights_[e] != w) changed_ = true;
    weights_[e] = w;
  }
  return true;
}

std::size_t RobustWeights::rejected_owned() const {
  std::size_t n = 0;
  for (std::size_t e : owned_candidates_) n += weights_[e] < 0.5 ? 1 : 0;
  return n;
}

}  // namespace asapp
