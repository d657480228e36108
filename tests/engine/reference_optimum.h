// An optimum of the rank-r relaxation computed by the tests themselves, independently of the engine
// and of `asapp certify`: centralized Riemannian Newton on the whole lifted problem (LiftedProblem's
// Hessian-vector product, truncated conjugate gradients), with a backtracking test on the gradient
// norm. No cost comparison is involved, so rounding of the cost does not stop the descent and the
// gradient norm gets to 1e-8 and below in a few iterations from a nearby start.
#ifndef ASAPP_TESTS_ENGINE_REFERENCE_OPTIMUM_H_
#define ASAPP_TESTS_ENGINE_REFERENCE_OPTIMUM_H_

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "asapp/geometry/lifted.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/problem/lifted_problem.h"

namespace asapp::testing {

struct ReferenceOptimum {
  double f_star = 0.0;    ///< Lifted cost tr(X Q X^T) at the optimum found.
  double gradnorm = 0.0;  ///< Riemannian gradient norm there.
  int iterations = 0;     ///< Newton iterations.
  Matrix X;
};

/// Newton from `start` (SE(d) poses, lifted with a fixed random lift) to a Riemannian gradient norm
/// below `tolerance`. Records a test failure when it does not get there.
inline ReferenceOptimum CentralizedOptimum(const PoseGraph& graph, const Poses& start, int rank,
                                           double tolerance = 1e-8) {
  constexpr int kMaxNewton = 60;
  constexpr int kMaxConjugateGradient = 5000;
  constexpr int kMaxHalvings = 30;
  const auto dot = [](const Matrix& a, const Matrix& b) { return a.cwiseProduct(b).sum(); };
  const LiftedProblem problem(graph);
  std::mt19937 rng(4242);
  ReferenceOptimum out;
  out.X = LiftPoses(start, RandomLift(rank, graph.dim(), rng));
  for (;; ++out.iterations) {
    const Matrix g = problem.RiemannianGradient(out.X);
    out.gradnorm = g.norm();
    if (out.gradnorm < tolerance || out.iterations == kMaxNewton) break;
    // Hess[V] = -g by conjugate gradients in the tangent space (stop on negative curvature).
    Matrix V = Matrix::Zero(g.rows(), g.cols()), r = -g, p = r;
    double rr = dot(r, r);
    const double forcing = std::min(0.1, std::sqrt(out.gradnorm)) * out.gradnorm;
    for (int k = 0; k < kMaxConjugateGradient; ++k) {
      const Matrix Hp = problem.HessianVectorProduct(out.X, p);
      const double curvature = dot(p, Hp);
      if (curvature <= 0.0) {
        if (k == 0) V = -g;
        break;
      }
      const double a = rr / curvature;
      V += a * p;
      r -= a * Hp;
      const double rr_next = dot(r, r);
      if (std::sqrt(rr_next) < forcing) break;
      p = problem.ProjectTangent(out.X, r + (rr_next / rr) * p);
      rr = rr_next;
    }
    // Backtrack until the gradient norm decreases.
    double t = 1.0;
    Matrix next = problem.Retract(out.X, V);
    for (int h = 0; h < kMaxHalvings && problem.RiemannianGradient(next).norm() >= (1.0 - 1e-4 * t) * out.gradnorm; ++h) {
      t *= 0.5;
      next = problem.Retract(out.X, t * V);
    }
    out.X = next;
  }
  out.f_star = problem.Cost(out.X);
  EXPECT_LT(out.gradnorm, tolerance) << "reference Newton stopped after " << out.iterations << " iterations";
  return out;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_ENGINE_REFERENCE_OPTIMUM_H_
