// One robot's part of the team's certificate (see asapp/solver/robot_certificate.h).
#include "asapp/solver/robot_certificate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "asapp/common/check.h"
#include "certificate_kernels.h"
#include "certificate_run.h"
#include "lifted_kernels.h"
#include "robot_share.h"

namespace asapp {

struct RobotCertificate::Impl : internal::RobotShare {
  using RobotShare::RobotShare;
  Matrix lambda, M, out, V_hat;
  SparseCholesky factor;
  internal::CoarseSpace coarse;  // its coarse vectors (own columns)
  Index coarse_offset = 0;
  Matrix coarse_inverse;  // every robot's copy; empty: no coarse level
};

RobotCertificate::RobotCertificate(const LocalProblem& problem, const RobotView& view, int num_robots,
                                   CertificateLink& link)
    : impl_(std::make_unique<Impl>(problem, view, num_robots, link)) {}

RobotCertificate::~RobotCertificate() = default;

Index RobotCertificate::size() const { return impl_->cols; }
std::uint64_t RobotCertificate::exchanges() const { return impl_->exchanges; }
std::uint64_t RobotCertificate::reductions() const { return impl_->reductions; }

void RobotCertificate::Linearize(const Matrix& X_a) {
  ASAPP_CHECK(X_a.cols() == impl_->cols) << "X_a has " << X_a.cols() << " columns, expected " << impl_->cols;
  internal::RobotLambda(impl_->WithNeighbours(X_a), impl_->incident, impl_->cols, impl_->d, &impl_->M, &impl_->lambda);
}

double RobotCertificate::Scale() {
  const SparseMatrix& Q = impl_->problem.Q_aa();
  const double scale = TeamMax(Q.rows() > 0 ? Q.diagonal().cwiseAbs().maxCoeff() : 0.0);
  return scale > 0.0 ? scale : 1.0;
}

bool RobotCertificate::FactorBlock(double shift) {
  return internal::FactorCertificateBlock(impl_->problem.Q_aa(), impl_->lambda, impl_->d, shift, &impl_->factor);
}

int RobotCertificate::dim() const { return impl_->d; }

double RobotCertificate::TeamMax(double value) { return impl_->Max(value); }

Index RobotCertificate::BuildCoarse(const Matrix& X_a, double floor) {
  Impl& m = *impl_;
  m.coarse.Build(X_a, m.d, 1);
  m.coarse_inverse.resize(0, 0);
  const Matrix S0 = m.CoarseGram(m.coarse, &m.lambda, &m.coarse_offset);  // U S U^T
  if (S0.size() == 0) return 0;
  m.coarse_inverse = internal::FlooredInverse(S0, floor);
  return S0.rows();
}

void RobotCertificate::DropCoarse() { impl_->coarse_inverse.resize(0, 0); }

void RobotCertificate::Apply(const Matrix& V, Matrix* AV) {
  impl_->Exchange(V, &impl_->V_hat);
  internal::CertificateRows(V, impl_->V_hat, impl_->problem.Q_aa(), impl_->Q_sa, impl_->lambda, impl_->d, AV);
}

void RobotCertificate::Precondition(const Matrix& V, Matrix* TV) {
  Impl& m = *impl_;
  m.factor.SolveRight(V, TV);
  if (m.coarse_inverse.size() > 0) m.AddCoarseCorrection(V, m.coarse, m.coarse_offset, m.coarse_inverse, TV);
}

Matrix RobotCertificate::Gram(const Matrix& A, const Matrix& B) {
  Matrix G = A * B.transpose();
  impl_->Sum(&G);
  return G;
}

double RobotCertificate::Cost(const Matrix& X_a) {
  Matrix f(1, 1);
  f(0, 0) = internal::EdgeCost(impl_->WithNeighbours(X_a), impl_->owned, impl_->d, nullptr);
  impl_->Sum(&f);
  return f(0, 0);
}

TeamVerification VerifyRobot(RobotCertificate& c, int robot, const Matrix& X_a, const TeamVerifyOptions& options) {
  std::string error;
  ASAPP_CHECK(options.IsValid(&error)) << "invalid TeamVerifyOptions: " << error;
  const auto start_time = std::chrono::steady_clock::now();
  const std::uint64_t exchanges = c.exchanges(), reductions = c.reductions();
  TeamVerification v;
  try {
    c.Linearize(X_a);
    v.scale = c.Scale();
    v.eta = options.eta_relative * v.scale;
    v.fallback_robots = c.FactorBlock(options.precondition_shift_relative * v.scale) ? 0 : 1;
    internal::RunCertificateEigensolver(
        c, internal::RandomStartRows(options.random_vectors, c.size(), options.seed, robot), options,
        [&] { return c.BuildCoarse(X_a, options.coarse_floor_relative * v.scale); }, [&] { c.DropCoarse(); }, &v);
    // Every rank holds the same v (team sums), so all take this branch or none.
    internal::ApplyScaleTest(options, [&] { return c.Gram(X_a, X_a).trace(); }, [&] { return c.Cost(X_a); }, &v);
  } catch (const std::runtime_error& e) {
    v.converged = v.certified = false;
    v.message = std::string("the team did not complete the verification: ") + e.what();
  }
  v.exchanges = c.exchanges() - exchanges;
  v.reductions = c.reductions() - reductions;
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return v;
}

TeamEscape EscapeSaddleRobot(RobotCertificate& c, const Matrix& X_a, const Matrix& v_a, double lambda,
                             Matrix* X_a_new, double initial_step, int max_halvings) {
  TeamEscape e;
  const Index r = X_a.rows(), n = X_a.cols();
  e.cost_before = c.Cost(X_a);
  ++e.trials;
  Matrix lifted = Matrix::Zero(r + 1, n), direction = Matrix::Zero(r + 1, n);
  lifted.topRows(r) = X_a;
  direction.row(r) = v_a;
  const int d = c.dim();
  const double block = c.TeamMax(internal::MaxRotationBlockNorm(v_a, d));  // this robot's, then the team's
  internal::BacktrackEscape(initial_step / (block > 0.0 ? block : 1.0), lambda, max_halvings,
                            [&](double alpha, Matrix* point) {
                              internal::RetractPolar(lifted, alpha * direction, d, point);
                              return c.Cost(*point);  // a team sum: the same verdict on every robot
                            },
                            X_a_new, &e);
  return e;
}

}  // namespace asapp
