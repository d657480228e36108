#include "asapp/agent/agent.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "asapp/agent/local_initialization.h"
#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rotation.h"

namespace asapp {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

}  // namespace

std::string AgentPhaseName(AgentPhase phase) {
  switch (phase) {
    case AgentPhase::kAligning:
      return "aligning";
    case AgentPhase::kChordal:
      return "chordal";
    case AgentPhase::kOptimising:
      return "optimising";
  }
  return "unknown";
}

std::string InitMethodName(InitMethod method) {
  switch (method) {
    case InitMethod::kOdometry:
      return "odometry";
    case InitMethod::kSpanningTree:
      return "spanning-tree";
    case InitMethod::kChordal:
      return "chordal";
    case InitMethod::kWarmStart:
      return "warm-start";
  }
  return "unknown";
}

std::optional<InitMethod> ParseInitMethod(const std::string& name) {
  for (InitMethod m : {InitMethod::kOdometry, InitMethod::kSpanningTree, InitMethod::kChordal, InitMethod::kWarmStart})
    if (InitMethodName(m) == name) return m;
  return std::nullopt;
}

std::string LocalSolverName(LocalSolver solver) {
  switch (solver) {
    case LocalSolver::kGradient:
      return "gradient";
    case LocalSolver::kTrustRegion:
      return "rtr";
  }
  return "unknown";
}

std::optional<LocalSolver> ParseLocalSolver(const std::string& name) {
  for (LocalSolver s : {LocalSolver::kGradient, LocalSolver::kTrustRegion})
    if (LocalSolverName(s) == name) return s;
  return std::nullopt;
}

bool AgentOptions::IsValid(std::string* error) const {
  if (!step.IsValid(error)) return false;
  if (robust.enabled && !robust.IsValid(error)) return false;
  if (local_solver == LocalSolver::kTrustRegion && rtr_iterations < 1) {
    if (error) *error = "rtr_iterations must be >= 1, got " + std::to_string(rtr_iterations);
    return false;
  }
  if (!(grad_tol >= 0.0)) {
    if (error) *error = "grad_tol must be >= 0";
    return false;
  }
  if (convergence_checks < 1) {
    if (error) *error = "convergence_checks must be >= 1";
    return false;
  }
  if (!(peer_timeout > 0.0)) {
    if (error) *error = "peer_timeout must be > 0";
    return false;
  }
  if (!(alignment_wait >= 0.0)) {
    if (error) *error = "alignment_wait must be >= 0";
    return false;
  }
  return true;
}

std::ostream& operator<<(std::ostream& os, const AgentOptions& o) {
  if (o.local_solver == LocalSolver::kTrustRegion) os << "local RTR x" << o.rtr_iterations << " per update; ";
  return os << o.step << "; init " << InitMethodName(o.init) << "; grad-tol " << o.grad_tol << " x"
            << o.convergence_checks << " checks; peer timeout " << o.peer_timeout << " s";
}

Agent::Agent(const RobotView& view, int num_robots, const AgentOptions& options, const Matrix& lift)
    : view_(view),
      num_robots_(num_robots),
      options_(options),
      lift_(lift),
      problem_(view),
      cache_(view.dim, static_cast<int>(lift.rows()), view.neighbour_poses, view.neighbour_pose_owner, view.neighbours),
      robust_(view, options.robust),
      robust_settled_(robust_.settled()),
      peer_status_(static_cast<std::size_t>(num_robots)),
      peer_status_time_(static_cast<std::size_t>(num_robots), 0.0),
      peer_done_streak_(static_cast<std::size_t>(num_robots), 0) {
  ASAPP_CHECK(lift.cols() == view.dim) << "lift must be r x d";
  telemetry_.staleness_updates = SampleReservoir(1 << 15, options.seed * 7919 + static_cast<std::uint64_t>(view.robot));
  telemetry_.staleness_s = SampleReservoir(1 << 15, options.seed * 104729 + static_cast<std::uint64_t>(view.robot));
  outgoing_.robot = view.robot;
  outgoing_.d = view.dim;
  outgoing_.r = static_cast<int>(lift.rows());
  outgoing_.poses.assign(view.separators.begin(), view.separators.end());
  for (std::size_t s : view.separators)
    separator_columns_.push_back(static_cast<Index>(
        std::lower_bound(view.own_poses.begin(), view.own_poses.end(), s) - view.own_poses.begin()));
}

bool Agent::Initialize(const Poses* global_estimate, std::string* error) {
  if (!options_.IsValid(error)) return false;
  if (options_.init == InitMethod::kWarmStart) {
    if (global_estimate == nullptr) {
      if (error) *error = "warm start needs an estimate";
      return false;
    }
    SetOwnPoses(EstimateFromGlobal(view_, *global_estimate));
    phase_ = AgentPhase::kOptimising;
  } else {
    local_estimate_ = options_.init != InitMethod::kOdometry && options_.local_chordal ? LocalChordalEstimate(view_)
                                                                                         : OdometryTreeEstimate(view_);
    SetOwnPoses(local_estimate_);
    // Robot 0's frame is the team frame; with odometry init every robot keeps its own frame;
    // with chordal every robot (robot 0 too) solves its part of the team's chordal problem first.
    const bool own_frame = options_.init == InitMethod::kOdometry || view_.robot == 0;
    phase_ = own_frame && options_.init != InitMethod::kChordal ? AgentPhase::kOptimising : AgentPhase::kAligning;
    if (options_.init == InitMethod::kChordal) {
      chordal_ = std::make_unique<DistributedChordal>(view_, local_estimate_, options_.chordal);
      if (!chordal_->Initialize(error)) return false;
      if (view_.robot == 0) phase_ = AgentPhase::kChordal;  // robot 0's frame is the team frame: Jacobi starts at once
    }
  }
  std::string message;
  if (!InitializeStepper(&message)) {
    if (error) *error = "robot " + std::to_string(view_.robot) + ": " + message;
    return false;
  }
  work_ = X_a_;
  cache_.Read(&Xhat_, &entries_);
  return true;
}

void Agent::SetOwnPoses(const Poses& team_poses) {
  std::lock_guard<std::mutex> lock(state_mutex_);
  X_a_ = LiftPoses(team_poses, lift_);
  stepper_.InvalidateCache();
}

void Agent::OnSeparators(const SeparatorMessage& m) {
  ++telemetry_.messages_received;
  telemetry_.bytes_received += m.ByteSize();
  const Index b = view_.dim + 1;
  const bool shape_ok = m.d == view_.dim && m.r == lift_.rows() && m.values.rows() == m.r &&
                        m.values.cols() == b * static_cast<Index>(m.poses.size()) && m.values.allFinite();
  if (m.phase != SeparatorPhase::kLifted) {  // distributed chordal values [R t], team frame
    if (!shape_ok) {
      ++telemetry_.messages_rejected;
      return;
    }
    if (chordal_) chordal_->OnValues(m.robot, m.sequence, m.phase, m.poses, m.values.topRows(view_.dim));
    // Lifted into the cache: they let a robot not yet in the team frame join it (phase 1 rotations
    // are projected for that), and final (phase 2) values are the first values of a neighbour
    // for the optimisation. A robot whose Jacobi runs needs nothing more from phase 1.
    const bool for_alignment = phase_ == AgentPhase::kAligning;
    if (m.phase == SeparatorPhase::kChordalRotations && !for_alignment) return;
    lifted_in_ = m;
    lifted_in_.phase = SeparatorPhase::kLifted;
    lifted_in_.aligned = true;
    for (Index k = 0; k < static_cast<Index>(m.poses.size()); ++k) {
      const auto R = m.values.block(0, k * b, view_.dim, view_.dim);
      lifted_in_.values.middleCols(k * b, view_.dim) = m.phase == SeparatorPhase::kChordalRotations ? Matrix(lift_ * ProjectToSO(R)) : Matrix(lift_ * R);
      lifted_in_.values.col(k * b + view_.dim) = lift_ * m.values.block(0, k * b + view_.dim, view_.dim, 1);
    }
    const CacheUpdate u = cache_.Apply(lifted_in_);
    if (u == CacheUpdate::kInvalid) ++telemetry_.messages_rejected;
    if (u == CacheUpdate::kApplied) cache_changed_ = true;
    return;
  }
  if (chordal_ && shape_ok && m.aligned) {
    // A neighbour that finished: its lifted values are final chordal values (through the lift).
    Matrix values(view_.dim, m.values.cols());
    for (Index k = 0; k < static_cast<Index>(m.poses.size()); ++k) {
      values.middleCols(k * b, view_.dim) = ProjectToSO(lift_.transpose() * m.values.middleCols(k * b, view_.dim));
      values.col(k * b + view_.dim) = lift_.transpose() * m.values.col(k * b + view_.dim);
    }
    chordal_->OnValues(m.robot, m.sequence, SeparatorPhase::kChordalFinal, m.poses, values);
  }
  const CacheUpdate u = cache_.Apply(m);
  if (u == CacheUpdate::kInvalid) ++telemetry_.messages_rejected;
  if (u == CacheUpdate::kApplied) {
    cache_changed_ = true;
    // The owner's weights of shared edges travel with its separators; only values the cache
    // took as newest are believed, so an old message cannot undo a newer weight.
    if (robust_.enabled() && !robust_.OnWeights(m.robot, m.edge_weights)) ++telemetry_.messages_rejected;
  }
}

void Agent::OnStatus(const StatusMessage& m) {
  ++telemetry_.messages_received;
  telemetry_.bytes_received += m.ByteSize();
  if (m.robot < 0 || m.robot >= num_robots_ || !std::isfinite(m.send_time)) {
    ++telemetry_.messages_rejected;
    return;
  }
  auto& slot = peer_status_[static_cast<std::size_t>(m.robot)];
  if (slot && m.sequence <= slot->sequence) return;
  // A peer's `done` counts once a later status of it says so again (kDoneConfirmations in a row):
  // one forged or corrupted status cannot stop the team (docs/SECURITY.md).
  int& streak = peer_done_streak_[static_cast<std::size_t>(m.robot)];
  streak = m.done ? (slot && slot->done ? streak + 1 : 1) : 0;
  slot = m;
  peer_status_time_[static_cast<std::size_t>(m.robot)] = clock_;
}

void Agent::PublishSeparators(Transport& transport, double now, std::uint64_t global_stamp) {
  clock_ = now;
  if (view_.separators.empty()) return;
  if (phase_ != AgentPhase::kOptimising) {
    if (phase_ != AgentPhase::kChordal) return;
    chordal_->FillMessage(static_cast<int>(lift_.rows()), &outgoing_);
    outgoing_.sequence = ++separator_sequence_;
    outgoing_.send_time = now;
    outgoing_.iteration = 0;
    outgoing_.global_stamp = global_stamp;
    outgoing_.tree_depth = tree_depth_;
    transport.PublishSeparators(outgoing_);
    ++telemetry_.messages_sent;
    telemetry_.bytes_sent += outgoing_.ByteSize() * view_.neighbours.size();
    ++telemetry_.init_messages_sent;
    return;
  }
  const Index b = view_.dim + 1;
  outgoing_.phase = SeparatorPhase::kLifted;
  outgoing_.sequence = ++separator_sequence_;
  outgoing_.send_time = now;
  outgoing_.iteration = telemetry_.updates;
  outgoing_.global_stamp = global_stamp;
  outgoing_.tree_depth = tree_depth_;
  outgoing_.aligned = true;
  if (robust_.enabled()) robust_.FillMessage(&outgoing_.edge_weights);
  outgoing_.values.resize(lift_.rows(), b * static_cast<Index>(view_.separators.size()));
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (std::size_t k = 0; k < separator_columns_.size(); ++k)
      outgoing_.values.middleCols(static_cast<Index>(k) * b, b) = X_a_.middleCols(separator_columns_[k] * b, b);
  }
  transport.PublishSeparators(outgoing_);
  ++telemetry_.messages_sent;
  telemetry_.bytes_sent += outgoing_.ByteSize() * view_.neighbours.size();
  if (!ready()) ++telemetry_.init_messages_sent;
}

void Agent::PublishStatus(Transport& transport, double now) {
  clock_ = now;
  if (!start_time_) start_time_ = now;
  // Own gradnorm for the test: fresh_gradnorm() while a neighbour still talks; when every
  // neighbour fell silent its last values are all there is, and the last gradnorm says how well
  // this robot fits them.
  bool neighbour_alive = false;
  for (int b : view_.neighbours) {
    const bool heard = peer_status_[static_cast<std::size_t>(b)].has_value();
    if (now - (heard ? peer_status_time_[static_cast<std::size_t>(b)] : *start_time_) <= options_.peer_timeout)
      neighbour_alive = true;
  }
  const double own_gradnorm = neighbour_alive ? fresh_gradnorm() : last_gradnorm_;
  if (!done() && ready()) {
    // Robust runs: nobody passes while a robot's own weights may still change.
    bool pass = own_gradnorm < options_.grad_tol && robust_.settled();
    for (int b = 0; b < num_robots_ && !done(); ++b) {
      if (b == view_.robot) continue;
      const auto& s = peer_status_[static_cast<std::size_t>(b)];
      if (s && s->done && peer_done_streak_[static_cast<std::size_t>(b)] >= kDoneConfirmations) {
        done_ = true;
        break;
      }
      const double heard = s ? peer_status_time_[static_cast<std::size_t>(b)] : *start_time_;
      if (now - heard > options_.peer_timeout) continue;  // silent peer: left out
      if (!s || !s->ready || !s->settled || !(s->gradnorm < options_.grad_tol)) pass = false;
    }
    consecutive_passes_ = pass ? consecutive_passes_ + 1 : 0;
    if (consecutive_passes_ >= options_.convergence_checks) done_ = true;
  }
  StatusMessage s;
  s.robot = view_.robot;
  s.sequence = ++status_sequence_;
  s.send_time = now;
  s.iteration = telemetry_.updates;
  s.gradnorm = own_gradnorm;
  s.ready = ready();
  s.done = done();
  s.settled = robust_.settled();
  s.gnc_max_r2 = robust_.plain_max_r2();
  s.gnc_stage = robust_.stage();
  transport.PublishStatus(s);
  ++telemetry_.messages_sent;
  telemetry_.bytes_sent += s.ByteSize() * static_cast<std::size_t>(std::max(0, num_robots_ - 1));
  if (!ready()) ++telemetry_.init_messages_sent;
}

bool Agent::InitStep(double now) {
  if (phase_ == AgentPhase::kOptimising) return false;
  if (phase_ == AgentPhase::kAligning) return TryAlign(now);  // with chordal, Jacobi then starts from the tree estimate
  if (!chordal_start_) chordal_start_ = now;
  bool changed = chordal_->Step();
  if (!chordal_->finished() && now - *chordal_start_ >= options_.chordal.max_seconds) {
    chordal_->Finish();
    changed = true;
  }
  chordal_iterations_ = chordal_->iterations();
  if (chordal_->finished()) {
    SetOwnPoses(chordal_->Estimate());  // already in the team frame (robot 0's anchor)
    work_ = X_a_;
    phase_ = AgentPhase::kOptimising;
    chordal_.reset();
    return true;
  }
  return changed;
}

bool Agent::CanSkipAlignmentForKrylov() const {
  return chordal_ && !chordal_start_ && (phase_ == AgentPhase::kAligning || phase_ == AgentPhase::kChordal);
}

void Agent::SkipAlignmentForKrylov() {
  ASAPP_CHECK(CanSkipAlignmentForKrylov()) << "robot " << view_.robot << " has no untouched chordal part";
  phase_ = AgentPhase::kChordal;
}

bool Agent::TryAlign(double now) {
  if (phase_ != AgentPhase::kAligning) return true;
  // Candidates T_team_local from every shared edge whose neighbour pose has an aligned value,
  // of the neighbours closest to robot 0 in the tree only (see AgentOptions::alignment_wait).
  Matrix values;
  std::vector<NeighbourEntry> entries;
  cache_.Read(&values, &entries);
  int depth = std::numeric_limits<int>::max();
  bool heard_all = true;
  for (const NeighbourEntry& e : entries) {
    if (e.received) depth = std::min(depth, e.tree_depth);
    heard_all = heard_all && e.received;
  }
  if (depth == std::numeric_limits<int>::max()) return false;
  if (depth > 0 && !heard_all && std::isfinite(now)) {
    if (!join_possible_since_) join_possible_since_ = now;
    if (now - *join_possible_since_ < options_.alignment_wait) return false;
  }
  const int d = view_.dim;
  const Index b = d + 1;
  const std::vector<std::size_t>& nbr = cache_.poses();
  Poses implied, local;  // per usable closure: own pose implied by the closure, and in the local frame
  std::vector<Matrix> implied_lifted;  // the same in the lifted space: r x (d+1)
  bool neighbours_moved = false;       // some neighbour value left the lift's column space
  for (const RelativeMeasurement& m : view_.shared_edges) {
    const bool own_is_i = std::binary_search(view_.own_poses.begin(), view_.own_poses.end(), m.i);
    const std::size_t own = own_is_i ? m.i : m.j, other = own_is_i ? m.j : m.i;
    const auto slot_it = std::lower_bound(nbr.begin(), nbr.end(), other);
    const Index slot = static_cast<Index>(slot_it - nbr.begin());
    const int owner = view_.neighbour_pose_owner[static_cast<std::size_t>(slot)];
    const auto e = std::lower_bound(view_.neighbours.begin(), view_.neighbours.end(), owner) - view_.neighbours.begin();
    const NeighbourEntry& entry = entries[static_cast<std::size_t>(e)];
    if (!entry.received || entry.tree_depth != depth) continue;
    const Pose team_other{ProjectToSO(lift_.transpose() * values.middleCols(slot * b, d)),
                          lift_.transpose() * values.col(slot * b + d)};
    const Pose meas{m.R, m.t};
    implied.push_back(own_is_i ? team_other * meas.Inverse() : team_other * meas);
    const Matrix Y = values.middleCols(slot * b, d);
    const Vector p = values.col(slot * b + d);
    const Pose step = own_is_i ? meas.Inverse() : meas;  // own = other * step
    Matrix X(Y.rows(), b);
    X.leftCols(d) = Y * step.R;
    X.col(d) = Y * step.t + p;
    implied_lifted.push_back(std::move(X));
    if ((Y - lift_ * (lift_.transpose() * Y)).norm() > 1e-9 * (1.0 + Y.norm())) neighbours_moved = true;
    const Index k = static_cast<Index>(
        std::lower_bound(view_.own_poses.begin(), view_.own_poses.end(), own) - view_.own_poses.begin());
    local.push_back(local_estimate_[static_cast<std::size_t>(k)]);
  }
  if (implied.empty()) return false;
  tree_depth_ = std::min(depth + 1, num_robots_ - 1);
  std::vector<std::size_t> inliers;
  const Pose T_team_local = AlignByAgreement(implied, local, options_.alignment_max_angle_deg * kDegToRad,
                                             options_.alignment_max_steps * TypicalStepLength(view_), &inliers);
  if (neighbours_moved && !chordal_) {
    // The neighbours optimise already (a late or restarted robot): join their lifted frame, not
    // the lift's, fitted to the same closures the agreement chose.
    const LiftedFrame f = FitLiftedFrame(implied_lifted, local, inliers);
    JoinedLifted(f.F, f.c);
    return true;
  }
  Poses team;
  team.reserve(local_estimate_.size());
  for (const Pose& p : local_estimate_) team.push_back(T_team_local * p);
  Joined(team);
  return true;
}

void Agent::Joined(const Poses& team_poses) {
  SetOwnPoses(team_poses);
  work_ = X_a_;
  if (chordal_) {
    chordal_->Restart(team_poses);
    phase_ = AgentPhase::kChordal;
  } else {
    phase_ = AgentPhase::kOptimising;
  }
}

void Agent::JoinedLifted(const Matrix& F, const Vector& c) {
  const int d = view_.dim;
  const Index b = d + 1;
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    for (std::size_t k = 0; k < local_estimate_.size(); ++k) {
      const Pose& p = local_estimate_[k];
      X_a_.middleCols(static_cast<Index>(k) * b, d) = F * p.R;
      X_a_.col(static_cast<Index>(k) * b + d) = F * p.t + c;
    }
    stepper_.InvalidateCache();
  }
  work_ = X_a_;
  phase_ = AgentPhase::kOptimising;  // straight into the optimisation its neighbours are in
}

bool Agent::ready() const { return phase_ == AgentPhase::kOptimising && cache_.Complete(); }

bool Agent::team_ready() const {
  if (!ready()) return false;
  for (int b = 0; b < num_robots_; ++b) {
    if (b == view_.robot) continue;
    const auto& s = peer_status_[static_cast<std::size_t>(b)];
    if (!s || !s->ready) return false;
  }
  return true;
}

LocalStepResult Agent::Update(double now, std::uint64_t global_updates) {
  ASAPP_DCHECK(ready()) << "Update before the agent is ready";
  clock_ = now;
  if (!first_update_time_) first_update_time_ = now;
  if (robust_.TakeChange()) RebuildWeightedProblem();
  cache_.Read(&Xhat_, &entries_);
  for (const NeighbourEntry& e : entries_) {
    telemetry_.staleness_s.Add(now - e.send_time);
    if (global_updates > 0) telemetry_.staleness_updates.Add(static_cast<double>(global_updates - std::min(global_updates, e.global_stamp)));
  }
  work_ = X_a_;  // same shape: no allocation
  const LocalStepResult result = options_.local_solver == LocalSolver::kTrustRegion ? rtr_stepper_.Step(Xhat_, &work_)
                                                                                    : stepper_.Step(Xhat_, &work_);
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    X_a_.swap(work_);
  }
  ++telemetry_.updates;
  update_count_.store(telemetry_.updates, std::memory_order_relaxed);
  last_gradnorm_ = result.gradnorm;
  if (cache_changed_) {
    fresh_gradnorm_ = result.gradnorm;
    cache_changed_ = false;
    updates_on_same_values_ = 0;
  } else {
    ++updates_on_same_values_;
  }
  if (robust_.enabled() && !robust_.settled()) RobustStageTest(fresh_gradnorm(), PeerResiduals(now), now);
  return result;
}

bool Agent::InitializeStepper(std::string* message) {
  if (options_.local_solver == LocalSolver::kTrustRegion) {
    LocalRtrOptions rtr;
    rtr.iterations = options_.rtr_iterations;
    rtr.objective.precondition = options_.step.precondition;
    rtr.objective.precond_delta_relative = options_.step.precond_delta_relative;
    if (rtr_stepper_.Initialize(problem_, rtr, message)) return true;
    *message = "local RTR: " + *message;
    return false;
  }
  if (stepper_.Initialize(problem_, options_.step, message)) return true;
  *message = "preconditioner: " + *message;
  return false;
}

void Agent::CopyState(Matrix* X_a) const {
  std::lock_guard<std::mutex> lock(state_mutex_);
  *X_a = X_a_;
}

void Agent::SetState(const Matrix& X_a) {
  ASAPP_CHECK(X_a.rows() == X_a_.rows() && X_a.cols() == X_a_.cols()) << "state shape mismatch";
  std::lock_guard<std::mutex> lock(state_mutex_);
  X_a_ = X_a;
  work_ = X_a_;
  stepper_.InvalidateCache();
}

void Agent::Relift(const Matrix& X_a) {
  ASAPP_CHECK(X_a.cols() == X_a_.cols() && X_a.rows() >= lift_.rows()) << "Relift: expected at least " << lift_.rows()
                                                                        << " rows and " << X_a_.cols() << " columns";
  const Index r = X_a.rows();
  Matrix lift = Matrix::Zero(r, view_.dim);
  lift.topRows(lift_.rows()) = lift_;
  lift_ = std::move(lift);
  cache_.Reset(static_cast<int>(r));
  outgoing_.r = static_cast<int>(r);
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    X_a_ = X_a;
    work_ = X_a_;
  }
  stepper_.InvalidateCache();
  if (options_.local_solver == LocalSolver::kTrustRegion) {
    std::string message;
    InitializeStepper(&message);  // its buffers follow the rank
  }
  done_ = false;
  consecutive_passes_ = 0;
  last_gradnorm_ = fresh_gradnorm_ = std::numeric_limits<double>::infinity();
  cache_changed_ = true;
  updates_on_same_values_ = 0;
  start_time_.reset();
  std::fill(peer_status_.begin(), peer_status_.end(), std::nullopt);
  std::fill(peer_status_time_.begin(), peer_status_time_.end(), 0.0);
  std::fill(peer_done_streak_.begin(), peer_done_streak_.end(), 0);
}

}  // namespace asapp
