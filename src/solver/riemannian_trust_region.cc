#include "asapp/solver/riemannian_trust_region.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "asapp/common/check.h"

namespace asapp {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

double FrobeniusDot(const Matrix& A, const Matrix& B) {
  return Eigen::Map<const Vector>(A.data(), A.size()).dot(Eigen::Map<const Vector>(B.data(), B.size()));
}

// Work space of the inner solver, kept across outer iterations so nothing is reallocated.
struct TcgWork {
  Matrix eta, Heta, r, z, delta, Hd;
};

struct TcgResult {
  int iterations = 0;
  TcgStopReason stop = TcgStopReason::kMaxIterations;
};

// Preconditioned Steihaug-Toint tCG for min <g, eta> + 1/2 <eta, H eta>, ||eta||_{P^{-1}} <= radius.
// On entry w.z = P g and z_r = <z, g>; on exit w.eta holds the step and w.Heta = H eta.
TcgResult TruncatedCg(RiemannianObjective& objective, const RtrOptions& o, const Matrix& g, double z_r, double radius,
                      double cost, Clock::time_point start, TcgWork& w, int* hessian_products) {
  TcgResult result;
  w.eta.setZero(g.rows(), g.cols());
  w.Heta.setZero(g.rows(), g.cols());
  w.r = g;
  w.delta = -w.z;
  double e_Pe = 0.0, e_Pd = 0.0, d_Pd = z_r;
  const double norm_r0 = std::sqrt(std::max(z_r, 0.0));
  const double scale = std::sqrt(std::max(std::abs(cost), std::numeric_limits<double>::min()));
  const double target = norm_r0 * std::min(o.tcg_kappa, std::pow(norm_r0 / scale, o.tcg_theta));
  const double radius2 = radius * radius;
  const bool timed = std::isfinite(o.time_limit_s);
  for (int j = 0; j < o.max_inner_iterations; ++j) {
    // Every CG iterate lowers the model, so the step so far is a fair trial when time runs out.
    if (j > 0 && timed && Seconds(start) >= o.time_limit_s) {
      result.stop = TcgStopReason::kTimeLimit;
      return result;
    }
    if (j > 0 && o.tcg_stop && j % o.tcg_stop_every == 0 && o.tcg_stop()) {
      result.stop = TcgStopReason::kStopRequested;
      return result;
    }
    objective.HessianVectorProduct(w.delta, &w.Hd);
    ++*hessian_products;
    result.iterations = j + 1;
    const double d_Hd = objective.Inner(w.delta, w.Hd);
    const double alpha = z_r / d_Hd;
    const double e_Pe_new = e_Pe + 2.0 * alpha * e_Pd + alpha * alpha * d_Pd;
    if (d_Hd <= 0.0 || !std::isfinite(alpha) || e_Pe_new >= radius2) {
      // Move to the boundary: the positive root tau of ||eta + tau delta||_{P^{-1}} = radius.
      const double tau = (-e_Pd + std::sqrt(std::max(e_Pd * e_Pd + d_Pd * (radius2 - e_Pe), 0.0))) / d_Pd;
      objective.Axpby(tau, w.delta, 1.0, &w.eta);
      objective.Axpby(tau, w.Hd, 1.0, &w.Heta);
      result.stop = d_Hd <= 0.0 ? TcgStopReason::kNegativeCurvature : TcgStopReason::kTrustRegionBoundary;
      return result;
    }
    e_Pe = e_Pe_new;
    objective.Axpby(alpha, w.delta, 1.0, &w.eta);
    objective.Axpby(alpha, w.Hd, 1.0, &w.Heta);
    objective.Axpby(alpha, w.Hd, 1.0, &w.r);
    objective.Precondition(w.r, &w.z);
    const double z_r_old = z_r;
    z_r = objective.Inner(w.z, w.r);
    if (z_r <= 0.0 || std::sqrt(z_r) <= target) {
      result.stop = TcgStopReason::kResidualTolerance;
      return result;
    }
    const double beta = z_r / z_r_old;
    objective.Axpby(-1.0, w.z, beta, &w.delta);
    e_Pd = beta * (e_Pd + alpha * d_Pd);
    d_Pd = z_r + beta * beta * d_Pd;
  }
  result.stop = TcgStopReason::kMaxIterations;
  return result;
}

// rho = actual / predicted decrease of the step in w.eta from f to f_new, both regularised so
// that round-off near convergence does not reject good steps; -inf for a non-finite trial cost
// or a model that predicts no decrease.
double StepQuality(RiemannianObjective& objective, double f, double f_new, const Matrix& g, const TcgWork& w) {
  const double model_decrease = -(objective.Inner(g, w.eta) + 0.5 * objective.Inner(w.eta, w.Heta));
  const double reg = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f));
  double rho = (f - f_new + reg) / (model_decrease + reg);
  if (!std::isfinite(f_new) || !(model_decrease + reg > 0.0)) rho = -std::numeric_limits<double>::infinity();
  return rho;
}

// The radius after a step of quality rho: shrunk by 4 for a poor step, doubled (up to
// max_radius) for a good one that tCG ended on the boundary or at negative curvature.
double UpdatedRadius(double radius, double rho, TcgStopReason stop, double max_radius) {
  if (rho < 0.25) {
    radius *= 0.25;
  } else if (rho > 0.75 && (stop == TcgStopReason::kNegativeCurvature || stop == TcgStopReason::kTrustRegionBoundary)) {
    radius = std::min(2.0 * radius, max_radius);
  }
  return radius;
}

// What the progress callback sees after outer iteration `iter`.
RtrIterationSummary IterationSummary(int iter, double f, double gnorm, double radius, double rho, bool accepted,
                                     const TcgResult& tcg, Clock::time_point start) {
  RtrIterationSummary it;
  it.iteration = iter;
  it.cost = f;
  it.gradient_norm = gnorm;
  it.radius = radius;
  it.rho = rho;
  it.accepted = accepted;
  it.inner_iterations = tcg.iterations;
  it.tcg_stop = tcg.stop;
  it.elapsed_s = Seconds(start);
  return it;
}

}  // namespace

double RiemannianObjective::Inner(const Matrix& A, const Matrix& B) { return FrobeniusDot(A, B); }
double RiemannianObjective::Norm(const Matrix& A) { return A.norm(); }
void RiemannianObjective::Axpby(double a, const Matrix& x, double b, Matrix* y) {
  auto out = Eigen::Map<Vector>(y->data(), y->size());
  const auto in = Eigen::Map<const Vector>(x.data(), x.size());
  if (b == 1.0) out += a * in;
  else out = a * in + b * out;
}

std::string RtrTerminationName(RtrTerminationReason reason) {
  switch (reason) {
    case RtrTerminationReason::kGradientTolerance: return "gradient_tolerance";
    case RtrTerminationReason::kDecrementTolerance: return "decrement_tolerance";
    case RtrTerminationReason::kStagnation: return "stagnation";
    case RtrTerminationReason::kTrustRegionTooSmall: return "trust_region_too_small";
    case RtrTerminationReason::kMaxIterations: return "max_iterations";
    case RtrTerminationReason::kTimeLimit: return "time_limit";
    case RtrTerminationReason::kUserStopped: return "user_stopped";
    case RtrTerminationReason::kNonFiniteCost: return "non_finite_cost";
  }
  return "unknown";
}

bool RtrOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (max_inner_iterations < 1) return fail("max_inner_iterations must be >= 1");
  if (!(gradient_tolerance >= 0.0)) return fail("gradient_tolerance must be >= 0");
  if (!(relative_decrement_tolerance >= 0.0)) return fail("relative_decrement_tolerance must be >= 0");
  if (!(relative_decrease_tolerance >= 0.0)) return fail("relative_decrease_tolerance must be >= 0");
  if (!(initial_radius >= 0.0) || !std::isfinite(initial_radius)) return fail("initial_radius must be finite and >= 0");
  if (!(max_radius_factor >= 1.0)) return fail("max_radius_factor must be >= 1");
  if (!(min_radius_ratio > 0.0 && min_radius_ratio < 1.0)) return fail("min_radius_ratio must be in (0, 1)");
  if (!(acceptance_ratio >= 0.0 && acceptance_ratio < 0.25)) return fail("acceptance_ratio must be in [0, 1/4)");
  if (!(tcg_kappa > 0.0 && tcg_kappa < 1.0)) return fail("tcg_kappa must be in (0, 1)");
  if (!(tcg_theta > 0.0)) return fail("tcg_theta must be > 0");
  if (tcg_stop_every < 1) return fail("tcg_stop_every must be >= 1");
  if (!(time_limit_s > 0.0)) return fail("time_limit_s must be > 0");
  return true;
}

std::ostream& operator<<(std::ostream& os, const RtrOptions& o) {
  os << "max_iterations = " << o.max_iterations << "\n"
     << "max_inner_iterations = " << o.max_inner_iterations << "\n"
     << "gradient_tolerance = " << o.gradient_tolerance << "\n"
     << "relative_decrement_tolerance = " << o.relative_decrement_tolerance << "\n"
     << "relative_decrease_tolerance = " << o.relative_decrease_tolerance << "\n"
     << "initial_radius = " << o.initial_radius << (o.initial_radius == 0.0 ? " (auto)" : "") << "\n"
     << "max_radius_factor = " << o.max_radius_factor << "\n"
     << "min_radius_ratio = " << o.min_radius_ratio << "\n"
     << "acceptance_ratio = " << o.acceptance_ratio << "\n"
     << "tcg_kappa = " << o.tcg_kappa << "\n"
     << "tcg_theta = " << o.tcg_theta << "\n"
     << "time_limit_s = " << o.time_limit_s << "\n";
  return os;
}

std::string RtrSummary::BriefReport() const {
  std::ostringstream os;
  os << std::setprecision(10) << "RTR: " << RtrTerminationName(termination) << " after " << iterations
     << " iterations (" << inner_iterations << " tCG), cost " << initial_cost << " -> " << final_cost
     << ", gradnorm " << std::setprecision(3) << final_gradient_norm << ", " << seconds << " s";
  return os.str();
}

std::string RtrSummary::FullReport() const {
  std::ostringstream os;
  os << std::setprecision(12) << "termination: " << RtrTerminationName(termination) << "\n"
     << "iterations: " << iterations << " (" << accepted_steps << " accepted)\n"
     << "tCG iterations: " << inner_iterations << ", Hessian-vector products: " << hessian_products << "\n"
     << "cost: " << initial_cost << " -> " << final_cost << "\n"
     << "gradient norm: " << initial_gradient_norm << " -> " << final_gradient_norm << "\n"
     << "decrement <g,Pg>/2: " << final_decrement << "\n"
     << "seconds: " << seconds << "\n";
  return os.str();
}

RtrSummary MinimizeTrustRegion(RiemannianObjective& objective, const RtrOptions& o, Matrix* X, Matrix* gradient) {
  std::string error;
  ASAPP_CHECK(o.IsValid(&error)) << "invalid RtrOptions: " << error;
  ASAPP_CHECK(X != nullptr) << "X is null";
  const Clock::time_point start = Clock::now();
  RtrSummary s;
  Matrix g, X_new;
  TcgWork w;
  double f = objective.Linearize(*X, &g);
  double gnorm = objective.Norm(g);
  s.initial_cost = f;
  s.initial_gradient_norm = gnorm;
  s.final_decrement = -1.0;
  s.termination = RtrTerminationReason::kMaxIterations;
  if (!std::isfinite(f) || !std::isfinite(gnorm)) {
    s.termination = RtrTerminationReason::kNonFiniteCost;
  } else {
    double radius = -1.0, radius0 = -1.0, max_radius = 0.0;
    bool stop = false;
    for (int iter = 1; iter <= o.max_iterations && !stop; ++iter) {
      if (gnorm <= o.gradient_tolerance) {
        s.termination = RtrTerminationReason::kGradientTolerance;
        break;
      }
      objective.Precondition(g, &w.z);
      const double z_r = objective.Inner(w.z, g);
      s.final_decrement = 0.5 * z_r;
      if (0.5 * z_r <= o.relative_decrement_tolerance * std::abs(f)) {
        s.termination = RtrTerminationReason::kDecrementTolerance;
        break;
      }
      if (Seconds(start) >= o.time_limit_s) {
        s.termination = RtrTerminationReason::kTimeLimit;
        break;
      }
      if (radius0 < 0.0) {
        radius0 = o.initial_radius > 0.0 ? o.initial_radius : std::sqrt(z_r);
        radius = radius0;
        max_radius = o.max_radius_factor * radius0;
      }
      const TcgResult tcg = TruncatedCg(objective, o, g, z_r, radius, f, start, w, &s.hessian_products);
      s.inner_iterations += tcg.iterations;
      s.iterations = iter;
      objective.Retract(w.eta, &X_new);
      const double f_new = objective.Cost(X_new);
      const double rho = StepQuality(objective, f, f_new, g, w);
      radius = UpdatedRadius(radius, rho, tcg.stop, max_radius);
      const bool accepted = rho > o.acceptance_ratio;
      if (accepted) {
        const double decrease = f - f_new;
        std::swap(*X, X_new);
        f = objective.Linearize(*X, &g);
        gnorm = objective.Norm(g);
        ++s.accepted_steps;
        if (decrease <= o.relative_decrease_tolerance * std::abs(f)) {
          s.termination = RtrTerminationReason::kStagnation;
          stop = true;
        }
      } else if (radius < o.min_radius_ratio * radius0) {
        s.termination = RtrTerminationReason::kTrustRegionTooSmall;
        stop = true;
      }
      if (o.callback && !o.callback(IterationSummary(iter, f, gnorm, radius, rho, accepted, tcg, start)) && !stop) {
        s.termination = RtrTerminationReason::kUserStopped;
        stop = true;
      }
    }
  }
  s.final_cost = f;
  s.final_gradient_norm = gnorm;
  s.seconds = Seconds(start);
  if (gradient != nullptr) *gradient = g;
  return s;
}

}  // namespace asapp
