// The robust (--robust gnc-tls) side of an Agent: its GNC stage test after an update or a round
// of the team's rounds, what it knows of its peers' stages, and its weighted problem's rebuild
// (see asapp/agent/agent.h, asapp/agent/robust_weights.h).
#include <algorithm>
#include <chrono>
#include <limits>
#include <string>

#include "asapp/agent/agent.h"
#include "asapp/common/check.h"

namespace asapp {

bool Agent::RobustStageTest(double gradnorm, const TeamResiduals& team, double now) {
  const int stage_before = robust_.stage();
  const bool changed = robust_.AfterUpdate(gradnorm, X_a_, Xhat_, team);
  if (robust_.stage() != stage_before) robust_stage_start_ = now;
  robust_stage_.store(robust_.stage(), std::memory_order_relaxed);
  robust_rejected_.store(static_cast<int>(robust_.rejected_owned()), std::memory_order_relaxed);
  robust_settled_.store(robust_.settled(), std::memory_order_relaxed);
  return changed;
}

bool Agent::RobustAfterRound(double gradnorm, const TeamResiduals& team) {
  if (!robust_.enabled() || robust_.settled()) return false;
  cache_.Read(&Xhat_, &entries_);
  return RobustStageTest(gradnorm, team, clock_);
}

bool Agent::RobustAfterRound(double gradnorm, const TeamResiduals& team, const Matrix& Xhat) {
  if (!robust_.enabled() || robust_.settled()) return false;
  const Index cols = static_cast<Index>(problem_.dim() + 1) * problem_.num_neighbour_poses();
  ASAPP_CHECK(Xhat.rows() == X_a_.rows() && Xhat.cols() == cols)
      << "robot " << view_.robot << ": neighbour values " << Xhat.rows() << " x " << Xhat.cols() << ", expected "
      << X_a_.rows() << " x " << cols;
  Xhat_ = Xhat;
  return RobustStageTest(gradnorm, team, clock_);
}

bool Agent::TakeOwnerWeights(int sender, const std::vector<EdgeWeight>& entries) {
  if (!robust_.enabled()) return true;
  return robust_.OnWeights(sender, entries);
}

std::vector<double> Agent::RobustKeptResidualsSq() {
  cache_.Read(&Xhat_, &entries_);
  return RobustKeptResidualsSq(Xhat_);
}

std::vector<double> Agent::RobustKeptResidualsSq(const Matrix& Xhat) const { return robust_.KeptResidualsSq(X_a_, Xhat); }

void Agent::RestartRobust(double threshold_sq) {
  robust_.Restart(threshold_sq);
  robust_stage_.store(0, std::memory_order_relaxed);
  robust_rejected_.store(0, std::memory_order_relaxed);
  robust_settled_.store(robust_.settled(), std::memory_order_relaxed);
}

bool Agent::ApplyWeightChanges() {
  if (!robust_.TakeChange()) return false;
  RebuildWeightedProblem();
  return true;
}

TeamResiduals Agent::PeerResiduals(double now) const {
  TeamResiduals t;
  for (int b = 0; b < num_robots_; ++b) {
    if (b == view_.robot) continue;
    const auto& s = peer_status_[static_cast<std::size_t>(b)];
    const double heard = s ? peer_status_time_[static_cast<std::size_t>(b)] : (start_time_ ? *start_time_ : now);
    if (now - heard > options_.peer_timeout) continue;  // silent peer: left out, as in the termination test
    // A neighbour's gradnorm counts only from a status it sent after this robot's stage began:
    // an older one describes the problem before the new weights (measured: with it, a robot now
    // and then ended a stage on values its neighbours had not settled and rejected inliers).
    const bool neighbour = std::binary_search(view_.neighbours.begin(), view_.neighbours.end(), b);
    const bool fresh = s && s->send_time >= robust_stage_start_;
    if (neighbour) t.neighbour_gradnorm = std::max(t.neighbour_gradnorm, fresh ? s->gradnorm : std::numeric_limits<double>::infinity());
    if (s && !s->settled) t.min_open_stage = std::min(t.min_open_stage, s->gnc_stage);
    if (!s || s->gnc_max_r2 < 0.0) {
      t.all_reported = false;
    } else {
      t.max_r2 = std::max(t.max_r2, s->gnc_max_r2);
    }
  }
  return t;
}

void Agent::RebuildWeightedProblem() {
  const auto start = std::chrono::steady_clock::now();
  problem_ = LocalProblem(robust_.WeightedView());
  std::string message;
  // The weights are floored and delta I is added: a failure here is a bug, not bad input.
  ASAPP_CHECK(InitializeStepper(&message)) << "robot " << view_.robot << ": refactorization for new weights failed: " << message;
  cache_changed_ = true;  // the next gradnorm measures the new problem
  ++telemetry_.robust_refactorizations;
  telemetry_.robust_refactorize_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace asapp
