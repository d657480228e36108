// The team's own certificate (see asapp/solver/team_certificate.h).
#include "asapp/solver/team_certificate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

#include "asapp/common/check.h"
#include "asapp/solver/certificate.h"
#include "asapp/solver/lobpcg.h"
#include "certificate_run.h"

namespace asapp {
namespace {

/// S(X) of the team as LOBPCG's operator.
class TeamCertificateOperator : public RowBlockOperator {
 public:
  explicit TeamCertificateOperator(TeamObjective& objective) : objective_(objective) {}
  Index size() const override { return objective_.total_cols(); }
  void Apply(const Matrix& V, Matrix* AV) override { objective_.CertificateProduct(V, AV); }
  void Precondition(const Matrix& V, Matrix* TV) override { objective_.CertificatePrecondition(V, TV); }
  Matrix Gram(const Matrix& A, const Matrix& B) override { return objective_.Gram(A, B); }

 private:
  TeamObjective& objective_;
};

std::uint64_t Sum(const std::vector<std::uint64_t>& v) { return std::accumulate(v.begin(), v.end(), std::uint64_t{0}); }

/// The start block: each robot's random rows (internal::RandomStartRows), side by side. (Not X's
/// rows nor the translation direction: at a critical point they are eigenvectors of eigenvalue
/// ~0, and the stopping rule would accept them before a negative eigenvalue showed.)
Matrix StartBlock(const TeamObjective& objective, const TeamVerifyOptions& options) {
  Matrix start(options.random_vectors, objective.total_cols());
  for (int a = 0; a < objective.num_robots(); ++a)
    start.middleCols(objective.offset(a), objective.cols(a)) =
        internal::RandomStartRows(options.random_vectors, objective.cols(a), options.seed, a);
  return start;
}

}  // namespace

namespace internal {

Matrix RandomStartRows(int rows, Index cols, unsigned seed, int robot) {
  std::mt19937_64 rng((static_cast<std::uint64_t>(seed) << 32) ^ static_cast<std::uint64_t>(robot));
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix start(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (Index c = 0; c < cols; ++c) start(i, c) = normal(rng);
  return start;
}

void RunCertificateEigensolver(RowBlockOperator& op, const Matrix& start, const TeamVerifyOptions& options,
                               const std::function<Index()>& build_coarse, const std::function<void()>& drop_coarse,
                               TeamVerification* v) {
  LobpcgOptions lobpcg;
  lobpcg.tolerance = options.tolerance_relative * v->scale;
  if (options.stop_at_saddle) lobpcg.stop_below = -v->eta;
  // With the coarse level first: fast at a critical point, where S_0's near-zero eigenvalues are
  // the team's null vectors; elsewhere its floored inverse can stall the method, and the block-
  // Jacobi level alone takes over with the rest of the iteration budget.
  LobpcgResult r;
  if (options.coarse) {
    v->coarse_dimension = build_coarse();
    lobpcg.max_iterations = std::min(options.coarse_iterations, options.max_iterations);
    r = LobpcgMinEigen(op, start, lobpcg);
    drop_coarse();
    v->iterations = r.iterations;
    v->products = r.products;
    v->coarse_converged = r.converged;
  }
  if (!r.converged) {
    lobpcg.max_iterations = std::max(1, options.max_iterations - v->iterations);
    r = LobpcgMinEigen(op, start, lobpcg);
    v->iterations += r.iterations;
    v->products += r.products;
  }
  v->converged = r.converged;
  v->lambda_min = r.eigenvalue;
  v->residual = r.residual;
  v->eigenvector = r.eigenvector;
  v->message = r.message;
  v->certified = v->converged && v->lambda_min >= -v->eta;
}

void ApplyScaleTest(const TeamVerifyOptions& options, const std::function<double()>& squared_norm,
                    const std::function<double()>& cost, TeamVerification* v) {
  // What the team's eigensolver resolves: its residual tolerance (0.1 eta by default). The team's
  // iterate is critical only to its gradient tolerance, so a smaller negative Ritz value can be
  // real curvature there without making X a saddle (a noise-free ring at f = 0 showed -4e-7).
  const double noise = options.tolerance_relative * v->scale;
  if (!v->certified || !(v->lambda_min < -noise) || options.saddle_cost_relative <= 0.0 || v->eigenvector.size() == 0)
    return;
  const double norm2 = squared_norm();
  const double f = cost();
  if (!SaddleForScale(v->lambda_min, norm2, f, options.saddle_cost_relative, noise)) return;
  v->certified = false;
  v->scale_saddle = true;
  std::ostringstream os;
  os << "lambda_min " << v->lambda_min << " passed -eta but is a saddle for the map's scale (|lambda| ||X||^2 = "
     << -v->lambda_min * norm2 << " > " << options.saddle_cost_relative
     << " |f| = " << options.saddle_cost_relative * std::abs(f) << ")";
  v->message = os.str();
}

void BacktrackEscape(double alpha0, double lambda, int max_halvings,
                     const std::function<double(double alpha, Matrix* point)>& trial, Matrix* accepted, TeamEscape* e) {
  Matrix point;
  double alpha = alpha0;
  for (int h = 0; h <= max_halvings; ++h, alpha *= 0.5) {
    const double f = trial(alpha, &point);
    ++e->trials;
    if (std::isfinite(f) && f < e->cost_before + 0.5 * lambda * alpha * alpha) {
      e->escaped = true;
      e->step = alpha;
      e->cost_after = f;
      *accepted = std::move(point);
      return;
    }
  }
}

double MaxRotationBlockNorm(const Matrix& v, int d) {
  const Index b = d + 1;
  double block = 0.0;
  for (Index k = 0; k < v.cols() / b; ++k) block = std::max(block, v.middleCols(k * b, d).norm());
  return block;
}

}  // namespace internal

bool TeamVerifyOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(eta_relative > 0.0) || !std::isfinite(eta_relative)) return fail("eta_relative must be finite and > 0");
  if (!(tolerance_relative > 0.0) || !std::isfinite(tolerance_relative))
    return fail("tolerance_relative must be finite and > 0");
  if (random_vectors < 1) return fail("random_vectors must be >= 1");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (coarse_iterations < 1) return fail("coarse_iterations must be >= 1");
  if (!(coarse_floor_relative > 0.0) || !std::isfinite(coarse_floor_relative))
    return fail("coarse_floor_relative must be finite and > 0");
  if (!(precondition_shift_relative > 0.0) || !std::isfinite(precondition_shift_relative))
    return fail("precondition_shift_relative must be finite and > 0");
  if (!(saddle_cost_relative >= 0.0) || !std::isfinite(saddle_cost_relative))
    return fail("saddle_cost_relative must be finite and >= 0");
  return true;
}

TeamVerification VerifyTeam(TeamObjective& objective, const Matrix& X, const TeamVerifyOptions& options) {
  std::string error;
  ASAPP_CHECK(options.IsValid(&error)) << "invalid TeamVerifyOptions: " << error;
  ASAPP_CHECK(X.cols() == objective.total_cols()) << "X is not a team vector";
  const auto start_time = std::chrono::steady_clock::now();
  const TeamTraffic before = objective.traffic();
  TeamVerification v;
  Matrix gradient;
  objective.Linearize(X, &gradient);  // each robot's Lambda blocks, from fresh separators
  v.fallback_robots = objective.FactorCertificateBlocks(options.precondition_shift_relative);
  v.scale = objective.CertificateScale();
  v.eta = options.eta_relative * v.scale;

  TeamCertificateOperator op(objective);
  internal::RunCertificateEigensolver(
      op, StartBlock(objective, options), options,
      [&] { return objective.BuildCertificateCoarseSpace(X, options.coarse_floor_relative); },
      [&] { objective.DropCertificateCoarseSpace(); }, &v);
  internal::ApplyScaleTest(options, [&] { return op.Gram(X, X).trace(); }, [&] { return objective.Cost(X); }, &v);
  const TeamTraffic& after = objective.traffic();
  v.exchanges = after.exchanges - before.exchanges;
  v.messages = Sum(after.messages_sent) - Sum(before.messages_sent);
  v.bytes = Sum(after.bytes_sent) - Sum(before.bytes_sent);
  v.reductions = after.reductions - before.reductions;
  v.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return v;
}

TeamEscape EscapeSaddle(TeamObjective& objective, const Matrix& X, const Matrix& v, double lambda, Matrix* X_new,
                        double initial_step, int max_halvings) {
  ASAPP_CHECK(v.rows() == 1 && v.cols() == X.cols() && X.cols() == objective.total_cols()) << "escape: shapes";
  TeamEscape e;
  const Index r = X.rows(), n = X.cols();
  e.cost_before = objective.Cost(X);
  ++e.trials;
  Matrix lifted = Matrix::Zero(r + 1, n), direction = Matrix::Zero(r + 1, n), gradient;
  lifted.topRows(r) = X;
  direction.row(r) = v;
  objective.Linearize(lifted, &gradient);  // every robot at [X_a; 0]: its retraction's base point
  // max_k ||v_{Y_k}||: each robot's maximum, then a max over robots.
  const double block = internal::MaxRotationBlockNorm(v, objective.dim());
  internal::BacktrackEscape(initial_step / (block > 0.0 ? block : 1.0), lambda, max_halvings,
                            [&](double alpha, Matrix* point) {
                              objective.Retract(alpha * direction, point);
                              return objective.Cost(*point);
                            },
                            X_new, &e);
  return e;
}

std::string BriefReport(const TeamVerification& v) {
  std::ostringstream os;
  os.precision(4);
  os << (v.certified ? "certified" : (v.converged ? "not certified" : "not converged")) << ": lambda_min "
     << v.lambda_min << " (eta " << v.eta << ", residual " << v.residual << "), " << v.iterations << " iterations, "
     << v.exchanges << " exchanges, " << v.reductions << " reductions, " << v.seconds << " s";
  if (!v.message.empty()) os << "; " << v.message;
  return os.str();
}

}  // namespace asapp
