/// \file
/// Reading and writing g2o pose graphs: 2D (VERTEX_SE2, EDGE_SE2) and 3D (VERTEX_SE3:QUAT,
/// EDGE_SE3:QUAT).
///
/// Weights from the information matrix (docs/DESIGN.md "The cost"):
/// - 2D, `EDGE_SE2 i j dx dy dth I11 I12 I13 I22 I23 I33`: kappa = I33,
///   tau = 2 / tr(inv([[I11, I12], [I12, I22]])).
/// - 3D, `EDGE_SE3:QUAT i j x y z qx qy qz qw` + the 21 upper-triangle entries of the 6 x 6
///   information (translation block first): kappa = 3 / (2 tr(inv(Omega_rot))),
///   tau = 3 / tr(inv(Omega_trans)).
/// Only the translation and rotation blocks of the information matrix enter the cost, so those
/// blocks must be positive definite (and give finite positive weights); cross terms between them
/// are ignored, and a file where they make the whole matrix indefinite is read with one warning
/// (file, count, first line). Quaternions are normalised. Blank lines and lines starting with '#' are skipped; `FIX` lines
/// are accepted and ignored (asapp fixes the gauge itself). Every edge line is one measurement
/// (duplicates are kept). VERTEX lines are optional and form the initial estimate.
/// Numbers: every number must be finite with magnitude at most kG2oMaxMagnitude, and each edge's
/// kappa and tau must lie in [kG2oMinWeight, kG2oMaxWeight]; within these limits the cost, its
/// gradient and the connection Laplacian stay finite for every graph the reader accepts.
/// Every malformed input throws ParseError `path:line: expected X, found 'Y'`, where Y quotes at
/// most ~80 printable characters of the input (common/quote.h).
#ifndef ASAPP_GRAPH_G2O_IO_H_
#define ASAPP_GRAPH_G2O_IO_H_

#include <functional>
#include <iosfwd>
#include <string>

#include "asapp/graph/pose_graph.h"

namespace asapp {

/// Largest magnitude of a number in a g2o file (coordinates, angles, quaternion components and
/// information entries); far beyond any real map, small enough that squares of sums stay finite.
constexpr double kG2oMaxMagnitude = 1e30;
/// Range of the weights kappa and tau derived from an information matrix.
constexpr double kG2oMinWeight = 1e-30;
constexpr double kG2oMaxWeight = 1e30;  ///< See kG2oMinWeight.

/// Options of the g2o reader.
struct G2oReadOptions {
  bool allow_unknown_tags = false;  ///< Skip unknown tags with a warning instead of failing.
  bool require_connected = true;    ///< Reject graphs whose measurement graph is disconnected.
  std::function<void(const std::string&)> warn;  ///< Receives warnings (default: asapp::Log).
};

/// Reads a pose graph from `path`. Throws ParseError on any malformed input (file:line).
PoseGraph ReadG2o(const std::string& path, const G2oReadOptions& options = {});

/// Reads a pose graph from a stream; `name` is used in error messages in place of a path.
PoseGraph ReadG2o(std::istream& in, const std::string& name, const G2oReadOptions& options = {});

/// Reads the VERTEX lines of an estimate file and returns one pose per vertex of `graph`, in the
/// graph's index order. Edge lines are ignored. Every vertex of the graph must be present and the
/// dimension must match; extra vertices are an error too.
Poses ReadG2oEstimate(const std::string& path, const PoseGraph& graph);
/// Stream version of ReadG2oEstimate.
Poses ReadG2oEstimate(std::istream& in, const std::string& name, const PoseGraph& graph);

/// Writes `graph` as g2o: VERTEX lines for `poses` (when non-empty; else for the initial estimate
/// if any), then one EDGE line per measurement with an isotropic information matrix that gives
/// back the same kappa and tau. Ids are the graph's input ids; numbers have 17 significant digits.
void WriteG2o(std::ostream& out, const PoseGraph& graph, const Poses& poses = {});
/// Writes to `path` atomically (a temporary file renamed into place). Throws InvalidInput on I/O errors.
void WriteG2o(const std::string& path, const PoseGraph& graph, const Poses& poses = {});

/// Writes only the VERTEX lines of `poses` with the ids of `graph`.
void WriteG2oPoses(std::ostream& out, const PoseGraph& graph, const Poses& poses);

}  // namespace asapp

#endif  // ASAPP_GRAPH_G2O_IO_H_
