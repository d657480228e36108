// g2o writing: vertices and edges with isotropic information matrices that keep kappa and tau.
#include <iomanip>
#include <limits>
#include <sstream>

#include "asapp/common/check.h"
#include "asapp/common/file_util.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"

namespace asapp {
namespace {

void WriteVertex(std::ostream& out, int d, std::uint64_t id, const Pose& p) {
  if (d == 2) {
    out << "VERTEX_SE2 " << id << ' ' << p.t(0) << ' ' << p.t(1) << ' ' << Angle2D(p.R) << '\n';
  } else {
    const Eigen::Quaterniond q = QuaternionFromRotation(p.R);
    out << "VERTEX_SE3:QUAT " << id << ' ' << p.t(0) << ' ' << p.t(1) << ' ' << p.t(2) << ' ' << q.x()
        << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
}

// Information matrices chosen so that the reader's formulas give back kappa and tau exactly:
// 2D: translation block tau*I2, rotation entry kappa. 3D: translation tau*I3, rotation 2 kappa*I3.
void WriteEdge(std::ostream& out, int d, const PoseGraph& graph, const RelativeMeasurement& m) {
  const std::uint64_t a = graph.id(m.i), b = graph.id(m.j);
  if (d == 2) {
    out << "EDGE_SE2 " << a << ' ' << b << ' ' << m.t(0) << ' ' << m.t(1) << ' ' << Angle2D(m.R) << ' '
        << m.tau << " 0 0 " << m.tau << " 0 " << m.kappa << '\n';
    return;
  }
  const Eigen::Quaterniond q = QuaternionFromRotation(m.R);
  out << "EDGE_SE3:QUAT " << a << ' ' << b << ' ' << m.t(0) << ' ' << m.t(1) << ' ' << m.t(2) << ' '
      << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w();
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) {
      const double v = r != c ? 0.0 : (r < 3 ? m.tau : 2.0 * m.kappa);
      out << ' ' << v;
    }
  out << '\n';
}

}  // namespace

void WriteG2oPoses(std::ostream& out, const PoseGraph& graph, const Poses& poses) {
  ASAPP_CHECK(poses.size() == graph.num_poses())
      << "writing " << poses.size() << " poses for a graph of " << graph.num_poses();
  const auto old_precision = out.precision(std::numeric_limits<double>::max_digits10);
  for (std::size_t k = 0; k < poses.size(); ++k) WriteVertex(out, graph.dim(), graph.id(k), poses[k]);
  out.precision(old_precision);
}

void WriteG2o(std::ostream& out, const PoseGraph& graph, const Poses& poses) {
  const Poses& vertices = poses.empty() ? graph.initial_estimate() : poses;
  if (!vertices.empty()) WriteG2oPoses(out, graph, vertices);
  const auto old_precision = out.precision(std::numeric_limits<double>::max_digits10);
  for (const RelativeMeasurement& m : graph.measurements()) WriteEdge(out, graph.dim(), graph, m);
  out.precision(old_precision);
}

void WriteG2o(const std::string& path, const PoseGraph& graph, const Poses& poses) {
  std::ostringstream ss;
  WriteG2o(ss, graph, poses);
  WriteFileAtomically(path, ss.str());
}

}  // namespace asapp
