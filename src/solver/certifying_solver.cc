#include "asapp/solver/certifying_solver.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "asapp/common/check.h"
#include "asapp/geometry/lifted.h"
#include "asapp/geometry/rounding.h"
#include "asapp/solver/chordal_initialization.h"
#include "lifted_kernels.h"

namespace asapp {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Re-expresses poses so that pose 0 is the identity (a global gauge change; the cost is unchanged).
void AnchorAtFirst(Poses* poses) {
  if (poses->empty()) return;
  const Pose inv = poses->front().Inverse();
  for (Pose& p : *poses) p = inv * p;
}

// Top-d subspace rounding (geometry/rounding.h), anchored at pose 0. With d stored rows the top-d
// subspace is all of R^d, U_d^T X is X up to one orthogonal transform, and rounding reduces to
// the determinant fix, one projection per block and the anchoring, done here without the SVD of
// the d x dn matrix of rotations.
Poses RoundLifted(const Matrix& X, int d) {
  if (X.rows() != d) return RoundTopSubspace(X, d, 0);
  Poses poses = MatrixToPoses(X, d);
  std::size_t positive = 0;
  for (const Pose& p : poses)
    if (p.R.determinant() > 0.0) ++positive;
  for (Pose& p : poses) {
    if (2 * positive < poses.size()) {  // mostly reflections: flip the last axis, as RoundTopSubspace
      p.R.row(d - 1) *= -1.0;
      p.t(d - 1) *= -1.0;
    }
    p.R = internal::NearestRotation(p.R);
  }
  AnchorAtFirst(&poses);
  return poses;
}

// Largest Frobenius norm of the rotation part v_{Y_k} of the per-pose blocks of v.
double MaxRotationBlockNorm(const Vector& v, int d) {
  const Index n = v.size() / (d + 1);
  double m = 0.0;
  for (Index k = 0; k < n; ++k) m = std::max(m, v.segment(k * (d + 1), d).norm());
  return m;
}

// Backtracking along [0; v^T] from [X; 0] (file comment of certifying_solver.h). On success X
// gains one row and holds the new point.
bool EscapeSaddle(LiftedObjective& objective, const CertifyOptions& o, const Vector& v, double lambda, double f,
                  Matrix* X, double* step, double* new_cost) {
  const Index r = X->rows(), N = X->cols();
  const int d = objective.dim();
  Matrix Xa = Matrix::Zero(r + 1, N);
  Xa.topRows(r) = *X;
  Matrix V = Matrix::Zero(r + 1, N);
  V.row(r) = v.transpose();
  Matrix gradient, trial;
  objective.Linearize(Xa, &gradient);
  const double block = MaxRotationBlockNorm(v, d);
  double alpha = o.escape_initial_step / (block > 0.0 ? block : 1.0);
  for (int h = 0; h <= o.escape_max_halvings; ++h, alpha *= 0.5) {
    const Matrix step_vector = alpha * V;
    objective.Retract(step_vector, &trial);
    const double f_trial = objective.Cost(trial);
    if (std::isfinite(f_trial) && f_trial < f + 0.5 * lambda * alpha * alpha) {
      *X = std::move(trial);
      *step = alpha;
      *new_cost = f_trial;
      return true;
    }
  }
  return false;
}

// The summary before any work: problem size, the initial rank and zeroed stage times.
CertifySummary EmptySummary(int d, std::size_t n, const Measurements& ms, const CertifyOptions& o) {
  CertifySummary s;
  s.dim = d;
  s.num_poses = n;
  s.num_measurements = ms.size();
  s.initial_rank = o.initial_rank;
  s.final_rank = o.initial_rank;
  s.lambda_min = std::numeric_limits<double>::quiet_NaN();
  s.suboptimality_bound = std::numeric_limits<double>::quiet_NaN();
  for (const char* name : {"build", "init", "optimise", "verify", "round"}) s.stages[name] = 0.0;
  return s;
}

// The start of the staircase: `initial` when given, else the chordal estimate. False (with the
// termination and message in `s`) when the chordal initialization fails; `why` is its reason.
bool StartingPoses(int d, std::size_t n, const Measurements& ms, const Poses* initial, std::string* why,
                   CertifySummary* s, Poses* poses) {
  if (initial != nullptr) {
    *poses = *initial;
    s->initialization = "given";
    return true;
  }
  std::optional<Poses> chordal = ChordalInitialization(d, n, ms, why);
  s->initialization = "chordal";
  if (!chordal) {
    s->termination = CertifyTerminationReason::kInitializationFailed;
    s->message = *why;
    return false;
  }
  *poses = std::move(*chordal);
  return true;
}

// RTR at one staircase rank from X, within what is left of the time limit; the caller's progress
// callback sees every iteration and can stop the solve.
RtrSummary MinimizeAtRank(LiftedObjective& objective, const CertifyOptions& o, int rank, Clock::time_point start,
                          Matrix* X, Matrix* gradient) {
  RtrOptions rtr = o.rtr;
  rtr.time_limit_s = std::max(o.time_limit_s - Since(start), 1e-9);
  bool user_stop = false;
  if (o.callback) {
    rtr.callback = [&o, &user_stop, rank, start](const RtrIterationSummary& it) {
      CertifyProgress p;
      p.rank = rank;
      p.rtr = it;
      p.elapsed_s = Since(start);
      if (!o.callback(p)) user_stop = true;
      return !user_stop;
    };
  }
  return MinimizeTrustRegion(objective, rtr, X, gradient);
}

// True (with the termination in `s`) when the staircase ends with this RTR run: it was stopped
// (time limit, user) or did not reach a critical point, and the certificate speaks of those only.
bool RtrEndsStaircase(const RtrSummary& rtr, int rank, CertifySummary* s) {
  if (rtr.termination == RtrTerminationReason::kTimeLimit || rtr.termination == RtrTerminationReason::kUserStopped) {
    s->termination = rtr.termination == RtrTerminationReason::kTimeLimit ? CertifyTerminationReason::kTimeLimit
                                                                         : CertifyTerminationReason::kUserStopped;
    return true;
  }
  if (rtr.termination == RtrTerminationReason::kMaxIterations ||
      rtr.termination == RtrTerminationReason::kNonFiniteCost) {
    s->termination = CertifyTerminationReason::kNotConverged;
    s->message = "RTR stopped by " + RtrTerminationName(rtr.termination) + " at rank " + std::to_string(rank);
    return true;
  }
  return false;
}

// After the certificate test at `rank`: true when the staircase should escape the saddle to the
// next rank, false (with the termination in `s`) when it ends here.
bool EscapeWanted(const CertificateResult& certificate, int rank, const CertifyOptions& o, Clock::time_point start,
                  const Matrix& X, double f, CertifySummary* s) {
  if (certificate.converged) s->lambda_min = certificate.lambda_min;
  // The scale test of a tolerated negative eigenvalue (header, "Scale of eta"); only with an
  // eigenvector to escape along.
  const bool scaled_saddle = certificate.certified && certificate.eigenvector.size() > 0 &&
                             SaddleForScale(certificate.lambda_min, X.squaredNorm(), f, o.saddle_cost_relative,
                                            o.certificate.lanczos_shift_relative * certificate.eta);
  if (!certificate.converged) {
    s->termination = CertifyTerminationReason::kEigensolverFailed;
    s->message = certificate.message;
  } else if (certificate.certified && !scaled_saddle) {
    s->termination = CertifyTerminationReason::kCertified;
    s->certified = true;
  } else if (rank >= o.max_rank) {
    s->termination = CertifyTerminationReason::kMaxRankReached;
  } else if (Since(start) >= o.time_limit_s) {
    s->termination = CertifyTerminationReason::kTimeLimit;
  } else {
    return true;
  }
  return false;
}

// The Riemannian staircase from X at the initial rank: RTR, the certificate test and, at a saddle,
// the escape to the next rank, until a termination reason is set in `s`. X ends at the last point.
void RunStaircase(LiftedObjective& objective, CertificateVerifier& verifier, const CertifyOptions& o,
                  Clock::time_point start, Matrix* X, Matrix* gradient, CertifySummary* s) {
  for (int rank = o.initial_rank;; ++rank) {
    s->final_rank = rank;
    StaircaseStep step;
    step.rank = rank;
    step.stored_rows = static_cast<int>(X->rows());
    Clock::time_point t = Clock::now();
    step.rtr = MinimizeAtRank(objective, o, rank, start, X, gradient);
    s->gradient_norm = step.rtr.final_gradient_norm;
    s->lifted_cost = step.rtr.final_cost;
    s->stages["optimise"] += Since(t);
    if (RtrEndsStaircase(step.rtr, rank, s)) {
      s->staircase.push_back(step);
      return;
    }
    t = Clock::now();
    const CertificateResult last = verifier.VerifyLambda(objective.lambda_blocks());
    s->stages["verify"] += Since(t);
    step.certificate = last;
    step.certificate.eigenvector = Vector();
    if (!EscapeWanted(last, rank, o, start, *X, step.rtr.final_cost, s)) {
      s->staircase.push_back(step);
      return;
    }
    t = Clock::now();
    const bool escaped = EscapeSaddle(objective, o, last.eigenvector, last.lambda_min, step.rtr.final_cost, X,
                                      &step.escape_step, &step.escape_cost);
    s->stages["optimise"] += Since(t);
    s->staircase.push_back(step);
    if (!escaped) {
      s->termination = CertifyTerminationReason::kEscapeFailed;
      // X is unchanged; the objective was moved to the lifted point, put it back.
      objective.Linearize(*X, gradient);
      return;
    }
  }
}

// round: top-d subspace, then (when certified and polish is on) RTR at rank d from the rounded
// poses; f*, the suboptimality bound and the factorization count go into `s`.
void RoundAndPolish(LiftedObjective& objective, const CertifyOptions& o, Clock::time_point start, const Matrix& X,
                    Matrix* gradient, CertifySummary* s) {
  const int d = objective.dim();
  const Clock::time_point t = Clock::now();
  s->poses = RoundLifted(X, d);
  s->X = X;
  s->rounded_cost = objective.Cost(PosesToMatrix(s->poses));
  s->f_star = s->rounded_cost;
  if (o.polish && s->certified && X.rows() > d) {
    Matrix T = PosesToMatrix(s->poses);
    RtrOptions rtr = o.rtr;
    rtr.time_limit_s = std::max(o.time_limit_s - Since(start), 1e-9);
    const RtrSummary polish = MinimizeTrustRegion(objective, rtr, &T, gradient);
    if (polish.final_cost < s->rounded_cost) {
      s->poses = MatrixToPoses(T, d);
      for (Pose& p : s->poses) p.R = internal::NearestRotation(p.R);
      AnchorAtFirst(&s->poses);
      s->f_star = objective.Cost(PosesToMatrix(s->poses));
    }
  }
  // f_relax <= f* <= f_star (header comment); a negative difference is round-off, reported as 0.
  if (s->certified) s->suboptimality_bound = std::max(0.0, s->f_star - s->lifted_cost);
  s->factorizations = objective.factorizations();
  s->stages["round"] = Since(t);
}

std::string Num(double x, int precision = 10) {
  std::ostringstream os;
  os << std::setprecision(precision) << x;
  return os.str();
}

}  // namespace

std::string CertifyTerminationName(CertifyTerminationReason reason) {
  switch (reason) {
    case CertifyTerminationReason::kCertified: return "certified";
    case CertifyTerminationReason::kMaxRankReached: return "max_rank_reached";
    case CertifyTerminationReason::kEscapeFailed: return "escape_failed";
    case CertifyTerminationReason::kEigensolverFailed: return "eigensolver_failed";
    case CertifyTerminationReason::kInitializationFailed: return "initialization_failed";
    case CertifyTerminationReason::kNotConverged: return "not_converged";
    case CertifyTerminationReason::kTimeLimit: return "time_limit";
    case CertifyTerminationReason::kUserStopped: return "user_stopped";
  }
  return "unknown";
}

RtrOptions DefaultCertifyRtrOptions() {
  RtrOptions o;
  o.max_iterations = 500;
  o.max_inner_iterations = 2000;
  o.relative_decrement_tolerance = 1e-14;
  o.relative_decrease_tolerance = 1e-15;
  return o;
}

bool CertifyOptions::IsValid(int d, std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (d != 2 && d != 3) return fail("dimension must be 2 or 3");
  if (initial_rank < d) return fail("initial rank " + std::to_string(initial_rank) + " is below d = " + std::to_string(d));
  if (max_rank < initial_rank)
    return fail("max rank " + std::to_string(max_rank) + " is below the initial rank " + std::to_string(initial_rank));
  std::string why;
  if (!rtr.IsValid(&why)) return fail("rtr: " + why);
  if (!certificate.IsValid(&why)) return fail("certificate: " + why);
  if (!objective.IsValid(&why)) return fail("objective: " + why);
  if (!(escape_initial_step > 0.0) || !std::isfinite(escape_initial_step))
    return fail("escape_initial_step must be finite and > 0");
  if (escape_max_halvings < 0) return fail("escape_max_halvings must be >= 0");
  if (!(saddle_cost_relative >= 0.0) || !std::isfinite(saddle_cost_relative))
    return fail("saddle_cost_relative must be finite and >= 0");
  if (!(time_limit_s > 0.0)) return fail("time_limit_s must be > 0");
  return true;
}

std::ostream& operator<<(std::ostream& os, const CertifyOptions& o) {
  os << "initial_rank = " << o.initial_rank << "\n"
     << "max_rank = " << o.max_rank << "\n"
     << "escape_initial_step = " << o.escape_initial_step << "\n"
     << "escape_max_halvings = " << o.escape_max_halvings << "\n"
     << "saddle_cost_relative = " << o.saddle_cost_relative << "\n"
     << "polish = " << (o.polish ? "true" : "false") << "\n"
     << "time_limit_s = " << o.time_limit_s << "\n"
     << "objective.preconditioner = " << PreconditionerName(o.objective.preconditioner) << "\n"
     << "objective.preconditioner_shift = " << o.objective.preconditioner_shift << "\n"
     << "objective.tangent_shift = " << o.objective.tangent_shift << "\n"
     << "objective.adaptive_switch_ratio = " << o.objective.adaptive_switch_ratio << "\n";
  std::ostringstream rtr, cert;
  rtr << o.rtr;
  cert << o.certificate;
  std::istringstream rtr_lines(rtr.str()), cert_lines(cert.str());
  for (std::string line; std::getline(rtr_lines, line);) os << "rtr." << line << "\n";
  for (std::string line; std::getline(cert_lines, line);) os << "certificate." << line << "\n";
  return os;
}

std::string CertifySummary::BriefReport() const {
  std::ostringstream os;
  os << (certified ? "certified" : "NOT certified (" + CertifyTerminationName(termination) + ")") << ": f* = "
     << Num(f_star, 12) << ", lambda_min = " << Num(lambda_min, 3) << " (eta " << Num(eta, 3) << "), rank "
     << final_rank << ", " << Num(seconds, 4) << " s";
  return os.str();
}

std::string CertifySummary::FullReport() const {
  std::ostringstream os;
  os << "problem: " << num_poses << " poses, " << num_measurements << " measurements, " << dim << "D\n"
     << "initialization: " << initialization << ", cost " << Num(initial_cost, 12) << "\n"
     << "preconditioner: " << preconditioner << " (Q + delta I with delta = " << Num(preconditioner_delta, 4) << "; "
     << factorizations << " factorizations in all)\n";
  for (const StaircaseStep& s : staircase) {
    os << "rank " << s.rank << " (" << s.stored_rows << " stored rows): " << s.rtr.BriefReport() << "\n"
       << "  certificate: ";
    if (s.certificate.converged) {
      os << "lambda_min = " << Num(s.certificate.lambda_min, 4) << (s.certificate.certified ? " >= " : " < ")
         << "-eta = " << Num(-s.certificate.eta, 4) << " (" << s.certificate.factorizations << " factorizations, "
         << s.certificate.operations << " solves, " << Num(s.certificate.seconds, 3) << " s)"
         << (s.certificate.certified && s.escape_step > 0.0 ? ", a saddle for the map's scale" : "") << "\n";
    } else {
      os << "not computed: " << s.certificate.message << "\n";
    }
    if (s.escape_step > 0.0) os << "  escape: step " << Num(s.escape_step, 4) << ", cost " << Num(s.escape_cost, 12) << "\n";
  }
  os << "result: " << (certified ? "certified global optimum" : "NOT certified") << " ("
     << CertifyTerminationName(termination) << ")\n"
     << "f* (MLE cost of the estimate): " << Num(f_star, 12) << "\n"
     << "lifted cost f_relax: " << Num(lifted_cost, 12) << "\n"
     << "suboptimality bound: " << Num(suboptimality_bound, 4);
  if (certified && f_star != 0.0) os << " (" << Num(suboptimality_bound / std::abs(f_star), 3) << " relative)";
  os << "\n"
     << "lambda_min: " << Num(lambda_min, 4) << ", eta = " << Num(eta, 4) << " (" << Num(eta_relative, 3)
     << " * max diag Q)\n"
     << "rank: " << initial_rank << " -> " << final_rank << "\n"
     << "stages (s):";
  for (const char* name : {"build", "init", "optimise", "verify", "round"}) {
    const auto it = stages.find(name);
    if (it != stages.end()) os << " " << name << " " << Num(it->second, 4);
  }
  os << ", total " << Num(seconds, 4) << "\n";
  if (!message.empty()) os << "note: " << message << "\n";
  return os.str();
}

CertifySummary SolveCertified(const PoseGraph& graph, const CertifyOptions& options, const Poses* initial) {
  return SolveCertified(graph.dim(), graph.num_poses(), graph.measurements(), options, initial);
}

CertifySummary SolveCertified(int d, std::size_t n, const Measurements& ms, const CertifyOptions& o,
                              const Poses* initial) {
  std::string error;
  ASAPP_CHECK(o.IsValid(d, &error)) << "invalid CertifyOptions: " << error;
  ASAPP_CHECK(n >= 1) << "no poses";
  ASAPP_CHECK(initial == nullptr || initial->size() == n) << "initial estimate has the wrong size";
  const Clock::time_point start = Clock::now();
  CertifySummary s = EmptySummary(d, n, ms, o);

  // build: Q and the preconditioner factor of Q + delta I.
  Clock::time_point t = Clock::now();
  LiftedObjective objective(d, n, ms, o.objective);
  const SparseMatrix& Q = objective.Q();
  std::string why;
  if (!objective.Setup(&why)) s.message = "preconditioner unavailable (" + why + "), RTR runs unpreconditioned";
  s.preconditioner_delta = objective.preconditioner_delta();
  s.preconditioner = PreconditionerName(o.objective.preconditioner);
  CertificateVerifier verifier(d, Q, o.certificate);
  s.eta = verifier.eta();
  s.eta_relative = o.certificate.eta_relative;
  s.stages["build"] = Since(t);

  // init: chordal, or the given estimate.
  t = Clock::now();
  Poses start_poses;
  if (!StartingPoses(d, n, ms, initial, &why, &s, &start_poses)) {
    s.seconds = Since(start);
    return s;
  }
  Matrix X = PosesToMatrix(start_poses);  // [T; 0] at rank r0, zero rows not stored
  s.initial_cost = objective.Cost(X);
  s.stages["init"] = Since(t);

  Matrix gradient;
  RunStaircase(objective, verifier, o, start, &X, &gradient, &s);
  RoundAndPolish(objective, o, start, X, &gradient, &s);
  s.seconds = Since(start);
  return s;
}

}  // namespace asapp
