#include "asapp/agent/distributed_chordal.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "asapp/agent/local_initialization.h"
#include "asapp/geometry/rotation.h"

namespace asapp {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

void AddBlock(Triplets& t, Index row, Index col, const Matrix& block) {
  for (Index c = 0; c < block.cols(); ++c)
    for (Index r = 0; r < block.rows(); ++r)
      if (block(r, c) != 0.0) t.emplace_back(row + r, col + c, block(r, c));
}

}  // namespace

DistributedChordal::DistributedChordal(const RobotView& view, const Poses& start, const ChordalOptions& options)
    : view_(view), options_(options), d_(view.dim), scale_(std::max(1e-12, TypicalStepLength(view))) {
  const std::size_t n = view.own_poses.size();
  unknown_of_own_.assign(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    if (view.robot == 0 && k == 0) continue;  // the anchor: team frame = robot 0's first pose
    unknown_of_own_[k] = static_cast<int>(own_of_unknown_.size());
    own_of_unknown_.push_back(static_cast<int>(k));
  }
  Restart(start);
  const std::size_t m = view.neighbour_poses.size();
  nbr_R_ = Matrix::Zero(d_, d_ * static_cast<Index>(m));
  nbr_t_ = Matrix::Zero(d_, static_cast<Index>(m));
  nbr_have_.assign(m, 0);
  int max_robot = view.robot;
  for (int b : view.neighbours) max_robot = std::max(max_robot, b);
  neighbour_of_robot_.assign(static_cast<std::size_t>(max_robot) + 1, -1);
  for (std::size_t k = 0; k < view.neighbours.size(); ++k)
    neighbour_of_robot_[static_cast<std::size_t>(view.neighbours[k])] = static_cast<int>(k);
  nbr_sequence_.assign(view.neighbours.size(), 0);
  nbr_phase_.assign(view.neighbours.size(), 0);

  auto end_of = [&](std::size_t pose) {
    End e;
    const auto own = std::lower_bound(view.own_poses.begin(), view.own_poses.end(), pose);
    if (own != view.own_poses.end() && *own == pose) {
      e.unknown = unknown_of_own_[static_cast<std::size_t>(own - view.own_poses.begin())];
    } else {
      e.neighbour = static_cast<int>(std::lower_bound(view.neighbour_poses.begin(), view.neighbour_poses.end(), pose) -
                                     view.neighbour_poses.begin());
    }
    return e;
  };
  for (const Measurements* list : {&view_.private_edges, &view_.shared_edges})
    for (const RelativeMeasurement& meas : *list) edges_.push_back(Edge{end_of(meas.i), end_of(meas.j), &meas});
}

void DistributedChordal::Restart(const Poses& start) {
  const Index u = static_cast<Index>(own_of_unknown_.size());
  W_.resize(d_, d_ * u);
  T_.resize(d_, u);
  for (Index s = 0; s < u; ++s) {
    const Pose& p = start[static_cast<std::size_t>(own_of_unknown_[static_cast<std::size_t>(s)])];
    W_.middleCols(s * d_, d_) = p.R;
    T_.col(s) = p.t;
  }
  if (stage_ != 3) stage_ = 1;
  stable_ = stage_steps_ = 0;
  fresh_input_ = true;
}

bool DistributedChordal::Initialize(std::string* error) {
  const Index u = static_cast<Index>(own_of_unknown_.size());
  if (u == 0) {  // robot 0 with the anchor only: nothing to solve
    stage_ = 3;
    return true;
  }
  Triplets h, l;
  const Matrix I = Matrix::Identity(d_, d_);
  for (const Edge& e : edges_) {
    const int i = e.i.unknown, j = e.j.unknown;
    const double kappa = e.m->kappa, tau = e.m->tau;
    if (i >= 0) {
      AddBlock(h, i * d_, i * d_, kappa * I);
      l.emplace_back(i, i, tau);
    }
    if (j >= 0) {
      AddBlock(h, j * d_, j * d_, kappa * I);
      l.emplace_back(j, j, tau);
    }
    if (i >= 0 && j >= 0) {
      AddBlock(h, i * d_, j * d_, -kappa * e.m->R);
      AddBlock(h, j * d_, i * d_, -kappa * e.m->R.transpose());
      l.emplace_back(i, j, -tau);
      l.emplace_back(j, i, -tau);
    }
  }
  H_.resize(d_ * u, d_ * u);
  L_.resize(u, u);
  H_.setFromTriplets(h.begin(), h.end());
  L_.setFromTriplets(l.begin(), l.end());
  std::string message;
  if (!rotation_factor_.Factorize(H_, &message) || !translation_factor_.Factorize(L_, &message)) {
    if (error) {
      *error = "robot " + std::to_string(view_.robot) +
               ": distributed chordal: the local system is singular (is every part of the robot's trajectory "
               "connected to a loop closure with another robot?): " + message;
    }
    return false;
  }
  return true;
}

void DistributedChordal::OnValues(int robot, std::uint64_t sequence, SeparatorPhase phase,
                                  const std::vector<std::uint64_t>& poses, const Matrix& values) {
  if (robot < 0 || robot >= static_cast<int>(neighbour_of_robot_.size())) return;
  const int k = neighbour_of_robot_[static_cast<std::size_t>(robot)];
  if (k < 0 || sequence <= nbr_sequence_[static_cast<std::size_t>(k)]) return;
  if (values.rows() != d_ || values.cols() != (d_ + 1) * static_cast<Index>(poses.size())) return;
  nbr_sequence_[static_cast<std::size_t>(k)] = sequence;
  nbr_phase_[static_cast<std::size_t>(k)] = SeparatorPhaseCode(phase);  // the stage the neighbour is in
  const Index b = d_ + 1;
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const auto it = std::lower_bound(view_.neighbour_poses.begin(), view_.neighbour_poses.end(), poses[p]);
    if (it == view_.neighbour_poses.end() || *it != poses[p]) continue;
    const std::size_t slot = static_cast<std::size_t>(it - view_.neighbour_poses.begin());
    if (view_.neighbour_pose_owner[slot] != robot) continue;
    nbr_R_.middleCols(static_cast<Index>(slot) * d_, d_) = values.middleCols(static_cast<Index>(p) * b, d_);
    nbr_t_.col(static_cast<Index>(slot)) = values.col(static_cast<Index>(p) * b + d_);
    nbr_have_[slot] = 1;
  }
  fresh_input_ = true;
}

bool DistributedChordal::InputsReady(int min_phase) const {
  for (char have : nbr_have_)
    if (!have) return false;
  for (int phase : nbr_phase_)
    if (phase < min_phase) return false;
  return true;
}

Matrix DistributedChordal::FixedRotation(const End& e) const {
  if (e.neighbour >= 0) return nbr_R_.middleCols(static_cast<Index>(e.neighbour) * d_, d_);
  return Matrix::Identity(d_, d_);
}

Vector DistributedChordal::FixedTranslation(const End& e) const {
  if (e.neighbour >= 0) return nbr_t_.col(e.neighbour);
  return Vector::Zero(d_);
}

Matrix DistributedChordal::RotationOf(const End& e) const {
  if (e.unknown >= 0) return W_.middleCols(static_cast<Index>(e.unknown) * d_, d_);
  return FixedRotation(e);
}

Matrix DistributedChordal::RotationAffine(const Matrix& nbr, bool with_constants) const {
  Matrix B = Matrix::Zero(d_, W_.cols());
  auto fixed = [&](const End& e) -> std::optional<Matrix> {
    if (e.neighbour >= 0) return Matrix(nbr.middleCols(static_cast<Index>(e.neighbour) * d_, d_));
    if (with_constants) return Matrix::Identity(d_, d_);  // the anchor
    return std::nullopt;
  };
  for (const Edge& e : edges_) {
    const int i = e.i.unknown, j = e.j.unknown;
    if ((i >= 0) == (j >= 0)) continue;  // both unknown: in H; both fixed: a constant
    if (i >= 0) {
      if (const auto R_j = fixed(e.j)) B.middleCols(static_cast<Index>(i) * d_, d_) -= e.m->kappa * *R_j * e.m->R.transpose();
    } else {
      if (const auto R_i = fixed(e.i)) B.middleCols(static_cast<Index>(j) * d_, d_) -= e.m->kappa * *R_i * e.m->R;
    }
  }
  return B;
}

Matrix DistributedChordal::TranslationAffine(const Matrix& nbr, bool with_constants) const {
  Matrix C = Matrix::Zero(d_, T_.cols());
  auto fixed = [&](const End& e) -> Vector {
    return e.neighbour >= 0 ? Vector(nbr.col(e.neighbour)) : Vector(Vector::Zero(d_));  // anchor: 0
  };
  for (const Edge& e : edges_) {
    const int i = e.i.unknown, j = e.j.unknown;
    if (i < 0 && j < 0) continue;
    const double tau = e.m->tau;
    const Vector v = with_constants ? Vector(RotationOf(e.i) * e.m->t) : Vector(Vector::Zero(d_));
    if (i >= 0 && j >= 0) {
      C.col(j) -= tau * v;
      C.col(i) += tau * v;
    } else if (i >= 0) {
      C.col(i) -= tau * (fixed(e.j) - v);
    } else {
      C.col(j) -= tau * (fixed(e.i) + v);
    }
  }
  return C;
}

void DistributedChordal::RotationStep() {
  B_ = RotationAffine(nbr_R_, /*with_constants=*/true);
  rotation_factor_.SolveRight(B_, &W_new_);
  W_new_ *= -1.0;
}

void DistributedChordal::TranslationStep() {
  C_ = TranslationAffine(nbr_t_, /*with_constants=*/true);
  translation_factor_.SolveRight(C_, &T_new_);
  T_new_ *= -1.0;
}

bool DistributedChordal::Step() {
  if (finished()) return false;
  if (!fresh_input_ || !InputsReady(stage_)) return false;
  fresh_input_ = false;
  const double u = static_cast<double>(own_of_unknown_.size());
  double change = 0.0;
  if (stage_ == 1) {
    RotationStep();
    change = (W_new_ - W_).norm() / std::sqrt(u);
    W_.swap(W_new_);
  } else {
    TranslationStep();
    change = (T_new_ - T_).norm() / std::sqrt(u) / scale_;
    T_.swap(T_new_);
  }
  ++iterations_;
  ++stage_steps_;
  const double tol = stage_ == 1 ? options_.rotation_tol : options_.translation_tol;
  stable_ = change < tol ? stable_ + 1 : 0;
  const bool exact = view_.neighbours.empty();  // nothing changes from outside: one solve is exact
  if (exact || stable_ >= options_.stable_checks || stage_steps_ >= options_.max_iterations) {
    if (stage_ == 1) {
      for (Index s = 0; s < W_.cols() / d_; ++s) W_.middleCols(s * d_, d_) = ProjectToSO(W_.middleCols(s * d_, d_));
      fresh_input_ = true;  // stage 2 may start on what is already there
    }
    ++stage_;
    stable_ = 0;
    stage_steps_ = 0;
  }
  return true;
}

void DistributedChordal::Finish() {
  if (finished()) return;
  if (stage_ == 1)
    for (Index s = 0; s < W_.cols() / d_; ++s) W_.middleCols(s * d_, d_) = ProjectToSO(W_.middleCols(s * d_, d_));
  stage_ = 3;
}

void DistributedChordal::FillMessage(int r, SeparatorMessage* m) const {
  const Index b = d_ + 1;
  m->phase = stage_ == 1 ? SeparatorPhase::kChordalRotations : SeparatorPhase::kChordalFinal;
  m->d = d_;
  m->r = r;
  m->aligned = false;
  m->poses.assign(view_.separators.begin(), view_.separators.end());
  m->values.setZero(r, b * static_cast<Index>(view_.separators.size()));
  for (std::size_t k = 0; k < view_.separators.size(); ++k) {
    const Index own = static_cast<Index>(
        std::lower_bound(view_.own_poses.begin(), view_.own_poses.end(), view_.separators[k]) - view_.own_poses.begin());
    const int s = unknown_of_own_[static_cast<std::size_t>(own)];
    if (s < 0) {
      m->values.block(0, static_cast<Index>(k) * b, d_, d_).setIdentity();
    } else {
      m->values.block(0, static_cast<Index>(k) * b, d_, d_) = W_.middleCols(static_cast<Index>(s) * d_, d_);
      m->values.block(0, static_cast<Index>(k) * b + d_, d_, 1) = T_.col(s);
    }
  }
}

Poses DistributedChordal::Estimate() const {
  Poses out;
  out.reserve(view_.own_poses.size());
  for (std::size_t k = 0; k < view_.own_poses.size(); ++k) {
    const int s = unknown_of_own_[k];
    if (s < 0) {
      out.push_back(Pose{Matrix::Identity(d_, d_), Vector::Zero(d_)});
    } else {
      out.push_back(Pose{ProjectToSO(W_.middleCols(static_cast<Index>(s) * d_, d_)), T_.col(s)});
    }
  }
  return out;
}

}  // namespace asapp

namespace asapp {

Matrix DistributedChordal::KrylovSeparators(KrylovVector which) const {
  const Index b = d_ + 1;
  Matrix values = Matrix::Zero(d_, b * static_cast<Index>(view_.separators.size()));
  const bool direction = which == KrylovVector::kDirection;
  for (std::size_t k = 0; k < view_.separators.size(); ++k) {
    const Index own = static_cast<Index>(
        std::lower_bound(view_.own_poses.begin(), view_.own_poses.end(), view_.separators[k]) - view_.own_poses.begin());
    const int s = unknown_of_own_[static_cast<std::size_t>(own)];
    const Index c = static_cast<Index>(k) * b;
    if (s < 0) {  // the anchor: fixed at the identity, so it never moves along a direction
      if (!direction) values.middleCols(c, d_).setIdentity();
    } else if (direction && stage_ == 1) {
      values.middleCols(c, d_) = kp_.middleCols(static_cast<Index>(s) * d_, d_);
    } else if (direction) {
      values.col(c + d_) = kp_.col(s);
    } else {
      values.middleCols(c, d_) = W_.middleCols(static_cast<Index>(s) * d_, d_);
      values.col(c + d_) = T_.col(s);
    }
  }
  return values;
}

void DistributedChordal::KrylovNeighbour(int robot, const std::vector<std::uint64_t>& poses, const Matrix& values,
                                         KrylovVector which) {
  const Index b = d_ + 1;
  if (kp_nbr_.cols() != (stage_ == 1 ? nbr_R_.cols() : nbr_t_.cols()))
    kp_nbr_ = Matrix::Zero(d_, stage_ == 1 ? nbr_R_.cols() : nbr_t_.cols());
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const auto it = std::lower_bound(view_.neighbour_poses.begin(), view_.neighbour_poses.end(), poses[p]);
    if (it == view_.neighbour_poses.end() || *it != poses[p]) continue;
    const std::size_t slot = static_cast<std::size_t>(it - view_.neighbour_poses.begin());
    if (view_.neighbour_pose_owner[slot] != robot) continue;
    const Index c = static_cast<Index>(p) * b, m = static_cast<Index>(slot);
    if (which == KrylovVector::kValues) {
      nbr_R_.middleCols(m * d_, d_) = values.middleCols(c, d_);
      nbr_t_.col(m) = values.col(c + d_);
      nbr_have_[slot] = 1;
    } else if (stage_ == 1) {
      kp_nbr_.middleCols(m * d_, d_) = values.middleCols(c, d_);
    } else {
      kp_nbr_.col(m) = values.col(c + d_);
    }
  }
}

DistributedChordal::KrylovSums DistributedChordal::KrylovStart() {
  if (finished() || own_of_unknown_.empty()) return {};
  const Matrix& x = StageValues();
  const Matrix b = stage_ == 1 ? RotationAffine(nbr_R_, true) : TranslationAffine(nbr_t_, true);
  kr_ = -(x * StageMatrix()) - b;
  StageFactor().SolveRight(kr_, &kz_);
  kp_ = kz_;
  kp_nbr_ = Matrix::Zero(d_, stage_ == 1 ? nbr_R_.cols() : nbr_t_.cols());
  return {kr_.cwiseProduct(kz_).sum(), kr_.squaredNorm()};
}

double DistributedChordal::KrylovProduct() {
  if (finished() || own_of_unknown_.empty()) return 0.0;
  kq_ = kp_ * StageMatrix() + (stage_ == 1 ? RotationAffine(kp_nbr_, false) : TranslationAffine(kp_nbr_, false));
  return kp_.cwiseProduct(kq_).sum();
}

DistributedChordal::KrylovSums DistributedChordal::KrylovUpdate(double alpha) {
  if (finished() || own_of_unknown_.empty()) return {};
  StageValues() += alpha * kp_;
  kr_ -= alpha * kq_;
  StageFactor().SolveRight(kr_, &kz_);
  ++iterations_;
  return {kr_.cwiseProduct(kz_).sum(), kr_.squaredNorm()};
}

void DistributedChordal::KrylovDirection(double beta) {
  if (finished() || own_of_unknown_.empty()) return;
  kp_ = kz_ + beta * kp_;
}

void DistributedChordal::KrylovEndStage() {
  if (finished()) return;
  if (stage_ == 1) {
    for (Index s = 0; s < W_.cols() / d_; ++s) W_.middleCols(s * d_, d_) = ProjectToSO(W_.middleCols(s * d_, d_));
    stage_ = 2;
  } else {
    stage_ = 3;
  }
  stable_ = stage_steps_ = 0;
  fresh_input_ = true;
}

}  // namespace asapp
