#include "asapp/agent/step_size.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "asapp/problem/local_problem.h"

namespace asapp {

double TheoremOneStep(const StepSizeInputs& in) {
  if (in.B <= 0.0) return 1.0 / in.L;
  // (sqrt(1 + 8c) - 1) / (4 c L) rewritten as 2 / ((sqrt(1 + 8c) + 1) L): the same value without
  // the cancellation that made the first form lose digits for small c (5 wrong digits at c = 1e-12).
  const double c = in.rho * in.alpha * in.alpha * in.B * in.B;
  return 2.0 / ((std::sqrt(1.0 + 8.0 * c) + 1.0) * in.L);
}

double LocalGershgorinBound(const RobotView& view) {
  const LocalProblem local(view);
  Vector row_sums = Vector::Zero(local.Q_aa().rows());
  for (const SparseMatrix* M : {&local.Q_aa(), &local.Q_as()}) {
    for (Index c = 0; c < M->outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(*M, c); it; ++it) row_sums(it.row()) += std::abs(it.value());
  }
  return row_sums.size() > 0 ? row_sums.maxCoeff() : 0.0;
}

double RobotGraphSparsity(const std::vector<RobotView>& views) {
  std::size_t max_degree = 0;
  for (const RobotView& v : views) max_degree = std::max(max_degree, v.neighbours.size());
  return views.empty() ? 1.0 : std::max<double>(1.0, static_cast<double>(max_degree)) / static_cast<double>(views.size());
}

double DelayBound(int robots, double rate_hz, double window_s, bool concurrent) {
  const double mean = static_cast<double>(robots) * rate_hz * window_s;
  const double poisson = mean > 0.0 ? std::ceil(mean + 3.0 * std::sqrt(mean)) : 0.0;
  return poisson + (concurrent ? static_cast<double>(robots - 1) : 0.0);
}

std::string DescribeStep(double step, const StepSizeInputs& in) {
  std::ostringstream ss;
  ss << "gamma = " << step << " (Theorem 1: L = " << in.L << (in.preconditioned ? " [preconditioned bound]" : " [2 lambda_max(Q), Gershgorin]")
     << ", alpha = " << in.alpha << ", rho = " << in.rho << ", B = " << in.B << " from rate " << in.rate_hz
     << " Hz x window " << in.window_s << " s)";
  return ss.str();
}

}  // namespace asapp
