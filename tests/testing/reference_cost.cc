#include "testing/reference_cost.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace asapp::testing {

RefGraph ReadReferenceGraph(const std::string& path) {
  RefGraph g;
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << "cannot open " << path;
    return g;
  }
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string tag;
    if (!(ss >> tag)) continue;
    if (tag == "VERTEX_SE2") {
      std::uint64_t id;
      double x, y, th;
      ss >> id >> x >> y >> th;
      RefPose p;
      p.R = Eigen::Rotation2Dd(th).toRotationMatrix();
      p.t = Eigen::Vector2d(x, y);
      g.vertices[id] = p;
      g.dim = 2;
    } else if (tag == "VERTEX_SE3:QUAT") {
      std::uint64_t id;
      double x, y, z, qx, qy, qz, qw;
      ss >> id >> x >> y >> z >> qx >> qy >> qz >> qw;
      RefPose p;
      p.R = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      p.t = Eigen::Vector3d(x, y, z);
      g.vertices[id] = p;
      g.dim = 3;
    } else if (tag == "EDGE_SE2") {
      RefEdge e;
      double dx, dy, dth, I11, I12, I13, I22, I23, I33;
      ss >> e.a >> e.b >> dx >> dy >> dth >> I11 >> I12 >> I13 >> I22 >> I23 >> I33;
      e.R = Eigen::Rotation2Dd(dth).toRotationMatrix();
      e.t = Eigen::Vector2d(dx, dy);
      // tau = 2 / tr(inv([[I11, I12], [I12, I22]])); the inverse's trace is (I11 + I22) / det.
      const double det = I11 * I22 - I12 * I12;
      e.tau = 2.0 / ((I11 + I22) / det);
      e.kappa = I33;
      g.edges.push_back(e);
      g.dim = 2;
    } else if (tag == "EDGE_SE3:QUAT") {
      RefEdge e;
      double x, y, z, qx, qy, qz, qw;
      ss >> e.a >> e.b >> x >> y >> z >> qx >> qy >> qz >> qw;
      Eigen::Matrix<double, 6, 6> I;
      for (int r = 0; r < 6; ++r)
        for (int c = r; c < 6; ++c) {
          ss >> I(r, c);
          I(c, r) = I(r, c);
        }
      e.R = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
      e.t = Eigen::Vector3d(x, y, z);
      const Eigen::Matrix3d It = I.topLeftCorner<3, 3>(), Ir = I.bottomRightCorner<3, 3>();
      e.tau = 3.0 / It.inverse().trace();
      e.kappa = 3.0 / (2.0 * Ir.inverse().trace());
      g.edges.push_back(e);
      g.dim = 3;
    }
    if (ss.fail()) ADD_FAILURE() << path << ": reference reader could not parse: " << line;
  }
  return g;
}

double ReferenceCost(const RefGraph& graph, const std::map<std::uint64_t, RefPose>& poses) {
  double total = 0.0;
  for (const RefEdge& e : graph.edges) {
    const RefPose& a = poses.at(e.a);
    const RefPose& b = poses.at(e.b);
    total += e.kappa * (b.R - a.R * e.R).squaredNorm() + e.tau * (b.t - a.t - a.R * e.t).squaredNorm();
  }
  return total;
}

}  // namespace asapp::testing
