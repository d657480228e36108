// An independent evaluation of the MLE cost, written for the tests: its own g2o tokenizer, its own
// weight formulas and a plain per-edge loop (no asapp parser, no connection Laplacian).
#ifndef ASAPP_TESTS_TESTING_REFERENCE_COST_H_
#define ASAPP_TESTS_TESTING_REFERENCE_COST_H_

#include <Eigen/Dense>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace asapp::testing {

/// One edge as the reference reader understands it.
struct RefEdge {
  std::uint64_t a = 0, b = 0;
  Eigen::MatrixXd R;  // relative rotation
  Eigen::VectorXd t;  // relative translation
  double kappa = 0, tau = 0;
};

/// Poses keyed by vertex id: rotation and translation.
struct RefPose {
  Eigen::MatrixXd R;
  Eigen::VectorXd t;
};

/// Edges and vertices of a g2o file read by the reference reader (2D or 3D; quaternions normalised).
struct RefGraph {
  int dim = 0;
  std::vector<RefEdge> edges;
  std::map<std::uint64_t, RefPose> vertices;
};

/// Reads a g2o file with the reference reader. Aborts the test (ADD_FAILURE) on anything odd.
RefGraph ReadReferenceGraph(const std::string& path);

/// sum_e kappa ||R_b - R_a Rt||_F^2 + tau ||t_b - t_a - R_a tt||^2 over the edges.
double ReferenceCost(const RefGraph& graph, const std::map<std::uint64_t, RefPose>& poses);

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_TESTING_REFERENCE_COST_H_
