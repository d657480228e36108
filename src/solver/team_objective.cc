// The team's cost robot by robot (see asapp/solver/team_objective.h).
#include "asapp/solver/team_objective.h"

#include <algorithm>
#include <cmath>


#include "asapp/common/check.h"
#include "asapp/problem/connection_laplacian.h"
#include "asapp/problem/sparse_product.h"
#include "asapp/solver/sparse_cholesky.h"
#include "common/worker_pool.h"
#include "certificate_kernels.h"
#include "lifted_kernels.h"
#include "tangent_hessian.h"
#include "team_objective_block.h"

namespace asapp {

namespace {

// delta of the tangent factors, relative to max diag Q_aa: it only has to make the gauge
// directions definite (as LiftedObjectiveOptions::tangent_shift).
constexpr double kTangentShift = 1e-10;

}  // namespace

TeamObjective::TeamObjective(std::vector<const LocalProblem*> problems, std::vector<const RobotView*> views) {
  ASAPP_CHECK(!problems.empty() && problems.size() == views.size()) << "one problem and one view per robot";
  d_ = problems.front()->dim();
  const Index b = d_ + 1;
  const std::size_t n = problems.size();
  // Where each robot's own poses start in a team vector, and each global pose's team column.
  std::vector<Index> team_column;
  for (std::size_t a = 0; a < n; ++a) {
    auto block = std::make_unique<Block>();
    block->problem = problems[a];
    block->robot = static_cast<int>(a);
    block->offset = total_cols_;
    block->cols = b * problems[a]->num_own_poses();
    total_cols_ += block->cols;
    for (std::size_t k = 0; k < problems[a]->own_poses().size(); ++k) {
      const std::size_t g = problems[a]->own_poses()[k];
      if (team_column.size() <= g) team_column.resize(g + 1, -1);
      team_column[g] = block->offset + static_cast<Index>(k) * b;
    }
    blocks_.push_back(std::move(block));
  }
  for (std::size_t a = 0; a < n; ++a) {
    Block& blk = *blocks_[a];
    const LocalProblem& p = *problems[a];
    const RobotView& v = *views[a];
    for (std::size_t g : p.neighbour_poses()) {
      ASAPP_CHECK(g < team_column.size() && team_column[g] >= 0) << "neighbour pose " << g << " has no owner";
      blk.source.push_back(team_column[g]);
    }
    blk.neighbours = v.neighbours;
    blk.separators_sent_to.assign(v.neighbours.size(), 0);
    blk.Q_sa = p.Q_as().transpose();
    blk.Q_sa.makeCompressed();
    internal::RobotEdgeTerms(p, v, &blk.incident, &blk.owned, &blk.private_local);
    // The shared edges' own-endpoint blocks: the diagonal blocks of their connection Laplacian.
    std::vector<Index> block_of_pose;
    for (const RelativeMeasurement& m : v.shared_edges)
      for (std::size_t pose : {m.i, m.j}) {
        if (block_of_pose.size() <= pose) block_of_pose.resize(pose + 1, -1);
        block_of_pose[pose] = internal::LocalBlock(p, pose);
      }
    const Index local_blocks = p.num_own_poses() + p.num_neighbour_poses();
    // Sparse: a dense copy would be (d+1)(n_a + m) square (288 MB per robot on city10000/5).
    const SparseMatrix L = BuildConnectionLaplacian(d_, v.shared_edges, block_of_pose, local_blocks);
    blk.shared_diagonal.setZero(b, b * p.num_own_poses());
    for (Index col = 0; col < b * p.num_own_poses(); ++col)
      for (SparseMatrix::InnerIterator it(L, col); it; ++it)
        if (it.row() / b == col / b) blk.shared_diagonal(it.row() % b, col) = it.value();
  }
  // How many separator poses robot a sends each neighbour: those the neighbour's problem reads.
  for (std::size_t to = 0; to < n; ++to) {
    const RobotView& v = *views[to];
    for (std::size_t k = 0; k < v.neighbour_pose_owner.size(); ++k) {
      Block& from = *blocks_[static_cast<std::size_t>(v.neighbour_pose_owner[k])];
      auto it = std::find(from.neighbours.begin(), from.neighbours.end(), static_cast<int>(to));
      ASAPP_CHECK(it != from.neighbours.end()) << "robot " << to << " reads a pose of a robot that is not its neighbour";
      ++from.separators_sent_to[static_cast<std::size_t>(it - from.neighbours.begin())];
    }
  }
  traffic_.messages_sent.assign(n, 0);
  traffic_.bytes_sent.assign(n, 0);
  pool_ = std::make_unique<internal::WorkerPool>(1);  // Setup may give it workers
}

TeamObjective::~TeamObjective() = default;

void TeamObjective::UseWorkers(int threads) {
  pool_ = std::make_unique<internal::WorkerPool>(std::max(1, std::min(threads, num_robots())));
}

bool TeamObjective::Setup(double delta_relative, std::string* message, int threads) {
  UseWorkers(threads);
  for (auto& blk : blocks_) {
    double scale = 1.0;
    std::string why;
    const bool factorized = internal::FactorShiftedBlock(blk->problem->Q_aa(), delta_relative, &blk->factor, &scale, &why);
    blk->tangent_delta = kTangentShift * scale;
    if (!factorized) {
      if (message) *message = "robot " + std::to_string(blk->robot) + ": " + why;
      return false;
    }
  }
  return true;
}

Index TeamObjective::offset(int a) const { return blocks_.at(static_cast<std::size_t>(a))->offset; }
Index TeamObjective::cols(int a) const { return blocks_.at(static_cast<std::size_t>(a))->cols; }
double TeamObjective::block_gradient_norm(int a) const { return blocks_.at(static_cast<std::size_t>(a))->gradnorm; }

void TeamObjective::CountExchange(const Matrix& V) {
  ASAPP_CHECK(V.cols() == total_cols_) << "team vector has " << V.cols() << " columns, expected " << total_cols_;
  const Index r = V.rows();
  ++traffic_.exchanges;
  for (auto& blk : blocks_) {
    for (std::size_t k = 0; k < blk->neighbours.size(); ++k) {
      ++traffic_.messages_sent[static_cast<std::size_t>(blk->robot)];
      traffic_.bytes_sent[static_cast<std::size_t>(blk->robot)] +=
          blk->separators_sent_to[k] * static_cast<std::uint64_t>(r * (d_ + 1)) * sizeof(double);
    }
  }
}

void TeamObjective::Receive(const Matrix& V, bool direction, Block& blk) const {
  const Index b = d_ + 1, r = V.rows();
  const Index na = blk.cols, m = static_cast<Index>(blk.source.size());
  Matrix& target = direction ? blk.V_hat : blk.Z;
  if (direction) {
    target.resize(r, b * m);
  } else {
    target.resize(r, na + b * m);
    target.leftCols(na) = V.middleCols(blk.offset, na);
  }
  const Index base = direction ? 0 : na;
  for (Index k = 0; k < m; ++k) target.middleCols(base + k * b, b) = V.middleCols(blk.source[static_cast<std::size_t>(k)], b);
}

void TeamObjective::FactorizeTangent(Block& blk) {
  // With Lambda the exact Hessian block; where that is not definite (far from a minimum), the
  // Gauss-Newton part alone, and the data-matrix factor when even that fails.
  blk.tangent_ok = blk.tangent->Factorize(blk.X_a, &blk.lambda, blk.tangent_delta, &blk.shared_diagonal) ||
                   blk.tangent->Factorize(blk.X_a, nullptr, blk.tangent_delta, &blk.shared_diagonal);
}

void TeamObjective::UseTangentPreconditioner() {
  if (tangent_mode_) return;
  tangent_mode_ = true;
  ForEachRobot([&](Block& blk) {
    blk.tangent = std::make_unique<internal::TangentHessian>(d_, blk.problem->num_own_poses(), blk.private_local);
    if (blk.X_a.size() > 0) FactorizeTangent(blk);
  });
}

void TeamObjective::ForEachRobot(const std::function<void(Block&)>& fn) {
  pool_->Run(num_robots(), [&](int a) { fn(*blocks_[static_cast<std::size_t>(a)]); });
}

double TeamObjective::Cost(const Matrix& X) {
  CountExchange(X);
  ForEachRobot([&](Block& blk) {
    Receive(X, /*direction=*/false, blk);
    blk.cost = internal::EdgeCost(blk.Z, blk.owned, d_, nullptr);
  });
  double f = 0.0;  // a team sum, in robot order (deterministic)
  for (auto& blk : blocks_) f += blk->cost;
  return f;
}

double TeamObjective::Linearize(const Matrix& X, Matrix* gradient) {
  CountExchange(X);
  gradient->resize(X.rows(), X.cols());
  ForEachRobot([&](Block& blk) {
    Receive(X, /*direction=*/false, blk);
    blk.cost = internal::EdgeCost(blk.Z, blk.owned, d_, nullptr);
    internal::RobotLambda(blk.Z, blk.incident, blk.cols, d_, &blk.M, &blk.lambda);
    const Matrix X_a = X.middleCols(blk.offset, blk.cols);
    internal::SubtractLambda(X_a, blk.lambda, d_, &blk.M);
    gradient->middleCols(blk.offset, blk.cols) = 2.0 * blk.M;
    blk.gradnorm = 2.0 * blk.M.norm();
    blk.X_a = X_a;
    if (blk.tangent) FactorizeTangent(blk);
  });
  if (using_coarse_level() && !tangent_mode_) BuildRefineCoarseSpace(X);
  double f = 0.0;
  for (auto& blk : blocks_) f += blk->cost;
  return f;
}

void TeamObjective::HessianVectorProduct(const Matrix& V, Matrix* HV) {
  CountExchange(V);
  HV->resize(V.rows(), V.cols());
  ForEachRobot([&](Block& blk) {
    Receive(V, /*direction=*/true, blk);
    const Matrix V_a = V.middleCols(blk.offset, blk.cols);
    MultiplyRight(V_a, blk.problem->Q_aa(), &blk.out);
    if (blk.V_hat.cols() > 0) blk.out.noalias() += blk.V_hat * blk.Q_sa;
    internal::SubtractLambda(V_a, blk.lambda, d_, &blk.out);
    internal::ProjectTangentInPlace(blk.X_a, d_, &blk.out);
    HV->middleCols(blk.offset, blk.cols) = 2.0 * blk.out;
  });
}

void TeamObjective::Precondition(const Matrix& V, Matrix* PV) {
  if (!tangent_mode_ && refine_coarse_inverse_.size() > 0) return PreconditionTwoLevel(V, PV);
  PV->resize(V.rows(), V.cols());
  ForEachRobot([&](Block& blk) {
    if (blk.tangent && blk.tangent_ok) {
      blk.tangent->Apply(V.middleCols(blk.offset, blk.cols), &blk.out);
      internal::ProjectTangentInPlace(blk.X_a, d_, &blk.out);
      PV->middleCols(blk.offset, blk.cols) = blk.out;
      return;
    }
    blk.factor.SolveRight(V.middleCols(blk.offset, blk.cols), &blk.out);
    internal::ProjectTangentInPlace(blk.X_a, d_, &blk.out);
    PV->middleCols(blk.offset, blk.cols) = 0.5 * blk.out;
  });
}

double TeamObjective::Inner(const Matrix& A, const Matrix& B) {
  ++traffic_.reductions;
  ForEachRobot([&](Block& blk) {
    const Index n = A.rows() * blk.cols, start = A.rows() * blk.offset;
    blk.inner = Eigen::Map<const Vector>(A.data() + start, n).dot(Eigen::Map<const Vector>(B.data() + start, n));
  });
  double sum = 0.0;  // a team sum, in robot order (deterministic)
  for (auto& blk : blocks_) sum += blk->inner;
  return sum;
}

double TeamObjective::Norm(const Matrix& A) { return std::sqrt(std::max(Inner(A, A), 0.0)); }

void TeamObjective::Axpby(double a, const Matrix& x, double b, Matrix* y) {
  ForEachRobot([&](Block& blk) {
    const Index n = x.rows() * blk.cols, start = x.rows() * blk.offset;
    auto out = Eigen::Map<Vector>(y->data() + start, n);
    const auto in = Eigen::Map<const Vector>(x.data() + start, n);
    if (b == 1.0) out += a * in;
    else out = a * in + b * out;
  });
}

void TeamObjective::Retract(const Matrix& V, Matrix* X_new) {
  X_new->resize(V.rows(), V.cols());
  ForEachRobot([&](Block& blk) {
    internal::RetractPolar(blk.X_a, V.middleCols(blk.offset, blk.cols), d_, &blk.out);
    X_new->middleCols(blk.offset, blk.cols) = blk.out;
  });
}

double TeamObjective::CertificateScale() const {
  double scale = 0.0;
  for (const auto& blk : blocks_) {
    const SparseMatrix& Q = blk->problem->Q_aa();
    if (Q.rows() > 0) scale = std::max(scale, Q.diagonal().cwiseAbs().maxCoeff());
  }
  return scale > 0.0 ? scale : 1.0;
}

int TeamObjective::FactorCertificateBlocks(double shift_relative) {
  const double shift = shift_relative * CertificateScale();
  ForEachRobot([&](Block& blk) {
    blk.certificate_ok =
        internal::FactorCertificateBlock(blk.problem->Q_aa(), blk.lambda, d_, shift, &blk.certificate_factor);
  });
  int fell_back = 0;
  for (const auto& blk : blocks_) fell_back += blk->certificate_ok ? 0 : 1;
  return fell_back;
}

void TeamObjective::CertificateProduct(const Matrix& V, Matrix* SV) {
  CountExchange(V);
  SV->resize(V.rows(), V.cols());
  ForEachRobot([&](Block& blk) {
    Receive(V, /*direction=*/true, blk);
    internal::CertificateRows(V.middleCols(blk.offset, blk.cols), blk.V_hat, blk.problem->Q_aa(), blk.Q_sa, blk.lambda,
                              d_, &blk.out);
    SV->middleCols(blk.offset, blk.cols) = blk.out;
  });
}

Matrix TeamObjective::Gram(const Matrix& A, const Matrix& B) {
  ++traffic_.reductions;
  ASAPP_CHECK(A.cols() == total_cols_ && B.cols() == total_cols_) << "Gram of vectors that are not team vectors";
  ForEachRobot([&](Block& blk) {
    blk.gram.noalias() = A.middleCols(blk.offset, blk.cols) * B.middleCols(blk.offset, blk.cols).transpose();
  });
  Matrix sum = Matrix::Zero(A.rows(), B.rows());  // a team sum, in robot order (deterministic)
  for (auto& blk : blocks_) sum += blk->gram;
  return sum;
}

}  // namespace asapp
