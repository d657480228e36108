// g2o parsing: tokenising, field conversion with file:line errors, and graph assembly.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/common/quote.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/symbol_key.h"

namespace asapp {
namespace {

/// "1e+30" style text of a limit for messages.
std::string FormatLimit(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

constexpr const char* kKnownTags = "a g2o tag (VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT, EDGE_SE3:QUAT, FIX)";

struct RawVertex {
  Pose pose;
  std::size_t line = 0;
};

struct RawEdge {
  std::uint64_t from = 0, to = 0;
  RelativeMeasurement m;
};

/// Everything the file says, before it is turned into a graph.
struct RawG2o {
  int dim = 0;                        // 0 until the first data line
  std::size_t dim_line = 0;           // line that fixed the dimension
  std::size_t num_lines = 0;
  std::map<std::uint64_t, RawVertex> vertices;
  std::vector<RawEdge> edges;
  std::size_t indefinite_information = 0;  // edges whose full information matrix is not PD
  std::size_t first_indefinite_line = 0;
};

/// One data line split into whitespace-separated fields, with conversion helpers that throw
/// ParseError naming the field.
class LineParser {
 public:
  LineParser(const std::string& path, std::size_t line, const std::vector<std::string>& fields)
      : path_(path), line_(line), fields_(fields) {}

  void ExpectFieldCount(std::size_t count) const {
    if (fields_.size() != count + 1) {
      throw ParseError(path_, line_,
                       std::to_string(count) + " fields after " + fields_[0],
                       std::to_string(fields_.size() - 1) + " fields");
    }
  }

  std::uint64_t Id(std::size_t k, const char* what) const {
    const std::string& s = fields_.at(k);
    const bool digits = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
    errno = 0;
    char* end = nullptr;
    const unsigned long long v = digits ? std::strtoull(s.c_str(), &end, 10) : 0;
    if (!digits || errno == ERANGE || end != s.c_str() + s.size())
      throw ParseError(path_, line_, std::string("a non-negative integer vertex id for ") + what, s);
    return static_cast<std::uint64_t>(v);
  }

  double Number(std::size_t k, const char* what) const {
    const std::string& s = fields_.at(k);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size())
      throw ParseError(path_, line_, std::string("a number for ") + what, s);
    if (!std::isfinite(v)) throw ParseError(path_, line_, std::string("a finite number for ") + what, s);
    if (!(std::abs(v) <= kG2oMaxMagnitude)) {
      throw ParseError(path_, line_,
                       std::string("a number of magnitude at most ") + FormatLimit(kG2oMaxMagnitude) + " for " + what, s);
    }
    return v;
  }

  /// Reads qx qy qz qw starting at field k into a unit quaternion.
  Eigen::Quaterniond Quaternion(std::size_t k) const {
    const double qx = Number(k, "qx"), qy = Number(k + 1, "qy"), qz = Number(k + 2, "qz"),
                 qw = Number(k + 3, "qw");
    Eigen::Quaterniond unit;
    double norm = 0.0;
    if (!NormalizeQuaternion(Eigen::Quaterniond(qw, qx, qy, qz), &unit, &norm) || !(norm > 1e-12)) {
      throw ParseError(path_, line_, "a non-zero quaternion (qx qy qz qw)",
                       fields_[k] + " " + fields_[k + 1] + " " + fields_[k + 2] + " " + fields_[k + 3]);
    }
    return unit;
  }

  /// Reads the upper triangle of a size x size symmetric matrix starting at field k, row-major.
  Matrix UpperTriangle(std::size_t k, int size) const {
    Matrix I(size, size);
    for (int r = 0; r < size; ++r)
      for (int c = r; c < size; ++c) {
        I(r, c) = I(c, r) = Number(k++, "an information matrix entry");
      }
    return I;
  }

  /// The block of an information matrix that a weight is computed from must be positive
  /// definite (the cost uses the rotation and translation blocks only; docs/ARCHITECTURE.md).
  void RequirePositiveDefinite(const Matrix& block, const char* which) const {
    Eigen::LLT<Matrix> llt(block);
    if (llt.info() != Eigen::Success) {
      std::ostringstream found;
      found << "eigenvalues " << Eigen::SelfAdjointEigenSolver<Matrix>(block).eigenvalues().transpose();
      throw ParseError(path_, line_, std::string("a positive definite ") + which + " block of the information matrix",
                       found.str());
    }
  }

  /// kappa or tau: finite, positive and in [kG2oMinWeight, kG2oMaxWeight]. A block can pass the
  /// Cholesky test and still give 0, inf or a denormal weight (e.g. with denormal entries); the
  /// range keeps the cost and its derivatives finite for any poses the reader accepts.
  double Weight(double w, const char* which) const {
    if (!(w >= kG2oMinWeight && w <= kG2oMaxWeight)) {  // also false for nan
      std::ostringstream found;
      found << which << " = " << w;
      throw ParseError(path_, line_,
                       std::string("an information matrix giving a finite positive ") + which + " in [" +
                           FormatLimit(kG2oMinWeight) + ", " + FormatLimit(kG2oMaxWeight) + "]",
                       found.str());
    }
    return w;
  }

  [[noreturn]] void Fail(const std::string& expected, const std::string& found) const {
    throw ParseError(path_, line_, expected, found);
  }

 private:
  const std::string& path_;
  std::size_t line_;
  const std::vector<std::string>& fields_;
};

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream ss(line);
  std::string f;
  while (ss >> f) fields.push_back(f);
  return fields;
}

void SetDimension(RawG2o& raw, int d, const std::string& tag, const LineParser& p, std::size_t line) {
  if (raw.dim == 0) {
    raw.dim = d;
    raw.dim_line = line;
  } else if (raw.dim != d) {
    p.Fail("a " + std::to_string(raw.dim) + "D tag (the file is " + std::to_string(raw.dim) +
               "D since line " + std::to_string(raw.dim_line) + ")",
           tag);
  }
}

void ParseVertex(RawG2o& raw, const LineParser& p, const std::vector<std::string>& f,
                 std::size_t line, int d) {
  p.ExpectFieldCount(d == 2 ? 4 : 8);
  const std::uint64_t id = p.Id(1, "the vertex");
  RawVertex v;
  v.line = line;
  if (d == 2) {
    v.pose = Pose{Rotation2D(p.Number(4, "theta")), Vector(2)};
    v.pose.t << p.Number(2, "x"), p.Number(3, "y");
  } else {
    v.pose = Pose{RotationFromQuaternion(p.Quaternion(5)), Vector(3)};
    v.pose.t << p.Number(2, "x"), p.Number(3, "y"), p.Number(4, "z");
  }
  auto [it, inserted] = raw.vertices.emplace(id, v);
  if (!inserted) {
    p.Fail("a vertex id not declared before (first declared at line " + std::to_string(it->second.line) + ")",
           f[1]);
  }
}

void ParseEdge(RawG2o& raw, const LineParser& p, const std::vector<std::string>& f,
               std::size_t line, int d) {
  p.ExpectFieldCount(d == 2 ? 11 : 30);
  RawEdge e;
  e.from = p.Id(1, "the first vertex");
  e.to = p.Id(2, "the second vertex");
  if (e.from == e.to) p.Fail("an edge between two different vertices", f[1] + " " + f[2]);
  RelativeMeasurement& m = e.m;
  m.line = line;
  Matrix I;
  if (d == 2) {
    m.t = Vector(2);
    m.t << p.Number(3, "dx"), p.Number(4, "dy");
    m.R = Rotation2D(p.Number(5, "dtheta"));
    I = p.UpperTriangle(6, 3);
    p.RequirePositiveDefinite(I.topLeftCorner(2, 2), "translation");
    p.RequirePositiveDefinite(I.bottomRightCorner(1, 1), "rotation");
    m.kappa = p.Weight(I(2, 2), "kappa");
    m.tau = p.Weight(2.0 / I.topLeftCorner(2, 2).inverse().trace(), "tau");
  } else {
    m.t = Vector(3);
    m.t << p.Number(3, "dx"), p.Number(4, "dy"), p.Number(5, "dz");
    m.R = RotationFromQuaternion(p.Quaternion(6));
    I = p.UpperTriangle(10, 6);
    p.RequirePositiveDefinite(I.topLeftCorner(3, 3), "translation");
    p.RequirePositiveDefinite(I.bottomRightCorner(3, 3), "rotation");
    m.tau = p.Weight(3.0 / I.topLeftCorner(3, 3).inverse().trace(), "tau");
    m.kappa = p.Weight(3.0 / (2.0 * I.bottomRightCorner(3, 3).inverse().trace()), "kappa");
  }
  // The whole matrix need not be positive definite (cross terms are not part of the cost): count
  // such edges for one warning per file.
  if (Eigen::LLT<Matrix>(I).info() != Eigen::Success) {
    if (raw.indefinite_information == 0) raw.first_indefinite_line = line;
    ++raw.indefinite_information;
  }
  raw.edges.push_back(std::move(e));
}

RawG2o ParseRaw(std::istream& in, const std::string& path, const G2oReadOptions& options) {
  RawG2o raw;
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::vector<std::string> f = SplitFields(text);
    if (f.empty() || f[0][0] == '#') continue;
    const LineParser p(path, line, f);
    const std::string& tag = f[0];
    if (tag == "VERTEX_SE2" || tag == "VERTEX_SE3:QUAT") {
      const int d = tag == "VERTEX_SE2" ? 2 : 3;
      SetDimension(raw, d, tag, p, line);
      ParseVertex(raw, p, f, line, d);
    } else if (tag == "EDGE_SE2" || tag == "EDGE_SE3:QUAT") {
      const int d = tag == "EDGE_SE2" ? 2 : 3;
      SetDimension(raw, d, tag, p, line);
      ParseEdge(raw, p, f, line, d);
    } else if (tag == "FIX") {
      continue;
    } else if (options.allow_unknown_tags) {
      const std::string msg = QuoteInput(path) + ":" + std::to_string(line) + ": warning: skipping unknown tag '" +
                              QuoteInput(tag) + "'";
      if (options.warn) options.warn(msg); else Log(LogLevel::kSummary, msg);
    } else {
      p.Fail(kKnownTags, tag);
    }
  }
  if (in.bad()) throw ParseError(path, line, "a readable file", "a read error");
  raw.num_lines = line;
  if (raw.indefinite_information > 0) {
    const std::string msg = QuoteInput(path) + ":" + std::to_string(raw.first_indefinite_line) + ": warning: " +
                            std::to_string(raw.indefinite_information) + " of " + std::to_string(raw.edges.size()) +
                            " edges have an information matrix that is not positive definite (first at this line); "
                            "their rotation and translation blocks are, and only those blocks give the weights "
                            "(kappa, tau), so the cross terms are ignored";
    if (options.warn) options.warn(msg); else Log(LogLevel::kSummary, msg);
  }
  return raw;
}

std::ifstream OpenOrThrow(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ParseError(path, 0, "a readable g2o file", std::string("cannot open: ") + std::strerror(errno));
  return in;
}

}  // namespace

PoseGraph ReadG2o(std::istream& in, const std::string& name, const G2oReadOptions& options) {
  RawG2o raw = ParseRaw(in, name, options);
  if (raw.edges.empty()) {
    throw ParseError(name, raw.num_lines + 1, "at least one edge (EDGE_SE2 or EDGE_SE3:QUAT)", "end of file");
  }
  // Collect ids: declared vertices if any, otherwise the edges' endpoints.
  std::vector<std::uint64_t> ids;
  std::map<std::uint64_t, std::size_t> first_line;  // where each id first appears
  for (const auto& [id, v] : raw.vertices) first_line.emplace(id, v.line);
  const bool declared = !raw.vertices.empty();
  for (const RawEdge& e : raw.edges) {
    for (std::uint64_t id : {e.from, e.to}) {
      if (declared && raw.vertices.count(id) == 0) {
        throw ParseError(name, e.m.line, "an edge between declared vertices (VERTEX lines are present)",
                         KeyToString(id));
      }
      auto it = first_line.find(id);
      if (it == first_line.end() || it->second > e.m.line) first_line[id] = e.m.line;
    }
  }
  ids.reserve(first_line.size());
  for (const auto& [id, l] : first_line) ids.push_back(id);

  std::map<std::uint64_t, std::size_t> index;
  for (std::size_t k = 0; k < ids.size(); ++k) index[ids[k]] = k;
  Measurements measurements;
  measurements.reserve(raw.edges.size());
  for (RawEdge& e : raw.edges) {
    e.m.i = index.at(e.from);
    e.m.j = index.at(e.to);
    measurements.push_back(std::move(e.m));
  }
  PoseGraph graph(raw.dim, ids, std::move(measurements));
  if (declared) {
    Poses initial;
    initial.reserve(ids.size());
    for (std::uint64_t id : ids) initial.push_back(raw.vertices.at(id).pose);
    graph.set_initial_estimate(std::move(initial));
  }
  if (options.require_connected) {
    const std::vector<std::size_t> comp = graph.ConnectedComponents();
    const std::size_t count = *std::max_element(comp.begin(), comp.end()) + 1;
    if (count > 1) {
      // Report the earliest line that mentions a vertex outside pose 0's component.
      std::size_t bad = 0, bad_line = 0;
      for (std::size_t k = 0; k < ids.size(); ++k) {
        const std::size_t l = first_line.at(ids[k]);
        if (comp[k] != 0 && (bad_line == 0 || l < bad_line)) {
          bad = k;
          bad_line = l;
        }
      }
      throw ParseError(name, bad_line,
                       "a connected pose graph (" + std::to_string(count) + " components; vertex " +
                           KeyToString(ids[0]) + " cannot reach this one)",
                       "vertex " + KeyToString(ids[bad]));
    }
  }
  return graph;
}

PoseGraph ReadG2o(const std::string& path, const G2oReadOptions& options) {
  std::ifstream in = OpenOrThrow(path);
  return ReadG2o(in, path, options);
}

Poses ReadG2oEstimate(std::istream& in, const std::string& name, const PoseGraph& graph) {
  G2oReadOptions options;
  options.allow_unknown_tags = true;
  options.warn = [](const std::string&) {};
  RawG2o raw = ParseRaw(in, name, options);
  if (raw.vertices.empty()) {
    throw ParseError(name, raw.num_lines + 1, "VERTEX lines with an estimate of every pose", "end of file");
  }
  if (raw.dim != graph.dim()) {
    throw ParseError(name, raw.dim_line, "a " + std::to_string(graph.dim()) + "D estimate (the graph is " +
                                             std::to_string(graph.dim()) + "D)",
                     std::to_string(raw.dim) + "D");
  }
  Poses poses;
  poses.reserve(graph.num_poses());
  for (std::uint64_t id : graph.ids()) {
    auto it = raw.vertices.find(id);
    if (it == raw.vertices.end()) {
      throw ParseError(name, raw.num_lines + 1, "a VERTEX line for every pose of the graph",
                       "no vertex " + KeyToString(id));
    }
    poses.push_back(it->second.pose);
  }
  for (const auto& [id, v] : raw.vertices) {
    if (graph.IndexOf(id) < 0) throw ParseError(name, v.line, "a vertex of the graph", KeyToString(id));
  }
  return poses;
}

Poses ReadG2oEstimate(const std::string& path, const PoseGraph& graph) {
  std::ifstream in = OpenOrThrow(path);
  return ReadG2oEstimate(in, path, graph);
}

}  // namespace asapp
