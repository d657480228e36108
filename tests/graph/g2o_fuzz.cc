#include "graph/g2o_fuzz.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/quote.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/chordal_initialization.h"
#include "testing/test_util.h"

namespace asapp::fuzz {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// A few graphs written out here so that the loop has edge-only files, FIX and comment lines,
// non-unit quaternions and symbol keys besides the hand-made graphs under data/.
std::string EdgeOnly2d() {
  return "EDGE_SE2 0 1 1 0 0.1 10 0 0 10 0 100\n"
         "EDGE_SE2 1 2 1 0 1.57 10 0.5 0 10 0 100\n"
         "EDGE_SE2 2 3 1 0.1 1.5 10 0 0.1 10 0 50\n"
         "EDGE_SE2 3 0 0.9 0 1.6 20 0 0 20 0 200\n";
}

std::string WithVertices3d() {
  return "# a 3D chain with a loop closure\n"
         "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
         "VERTEX_SE3:QUAT 1 1 0 0 0 0 0.1 0.99\n"
         "VERTEX_SE3:QUAT 2 2 0.1 0 0.01 0 0.2 2\n"
         "FIX 0\n"
         "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.1 0.99 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 400 0 0 400 0 400\n"
         "EDGE_SE3:QUAT 1 2 1 0.1 0 0.01 0 0.1 1 100 1 0 0 0 0 100 0 0 0 0 100 0 0 0 400 0 0 400 0 400\n"
         "\n"
         "EDGE_SE3:QUAT 0 2 2 0.1 0 0 0 0.2 0.98 50 0 0 0 0 0 50 0 0 0 0 50 0 0 0 200 0 0 200 0 200\n";
}

std::string SymbolKeys2d() {
  // 'a' << 56 = 6989586621679009792 and 'b' << 56 = 7061644215716937728.
  return "VERTEX_SE2 6989586621679009792 0 0 0\n"
         "VERTEX_SE2 6989586621679009793 1 0 0\n"
         "VERTEX_SE2 7061644215716937728 0 1 0\n"
         "EDGE_SE2 6989586621679009792 6989586621679009793 1 0 0 1 0 0 1 0 1\n"
         "EDGE_SE2 6989586621679009793 7061644215716937728 -1 1 0 1 0 0 1 0 1\n"
         "EDGE_SE2 7061644215716937728 6989586621679009792 0 -1 0 1 0 0 1 0 1\n";
}

const std::vector<std::string>& ExtremeTokens() {
  static const std::vector<std::string> tokens = {
      "1e308", "-1e308", "1.7976931348623157e308", "1.8e308", "-0", "-0.0", "0", "nan", "-nan", "NaN",
      "inf", "-inf", "infinity", "1e-320", "-1e-320", "4.9e-324", "2.2250738585072014e-308", "1e154",
      "1e155", "1e200", "1e30", "1.0000001e30", "1e31", "-1e30", "1e-30", "1e-31", "2e-30", "-1",
      "18446744073709551615", "18446744073709551616", "9223372036854775807", "0x1p1023", "0x1p-1074",
      "1e", "e5", ".", "-", "+1", "1,5", "1.5.5", "0x", "00000000000000000000001", "6989586621679009792"};
  return tokens;
}

const std::vector<std::string>& TagTokens() {
  static const std::vector<std::string> tags = {"VERTEX_SE2", "EDGE_SE2",  "VERTEX_SE3:QUAT", "EDGE_SE3:QUAT",
                                                "FIX",        "#",         "EDGE_SE2_XY",     "VERTEX_XY",
                                                "edge_se2",   "EDGE_SE3:", "\x1b[31mEDGE_SE2\x1b[0m"};
  return tags;
}

std::size_t Uniform(std::mt19937_64& rng, std::size_t n) {  // in [0, n), n > 0
  return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
}

/// [begin, end) of the token that holds byte `pos` (or an empty range at pos if it is a space).
std::pair<std::size_t, std::size_t> TokenAt(const std::string& text, std::size_t pos) {
  auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; };
  std::size_t b = pos, e = pos;
  while (b > 0 && !space(text[b - 1])) --b;
  while (e < text.size() && !space(text[e])) ++e;
  return {b, e};
}

void ReplaceToken(std::string& text, const std::string& with, std::mt19937_64& rng) {
  if (text.empty()) {
    text = with;
    return;
  }
  const auto [b, e] = TokenAt(text, Uniform(rng, text.size()));
  text.replace(b, e - b, with);
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    lines.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  return lines;
}

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

std::string LongToken(std::mt19937_64& rng) {
  const std::size_t n = 100 + Uniform(rng, 5000);
  switch (Uniform(rng, 4)) {
    case 0: return std::string(n, '9');                         // a huge integer / overflowing number
    case 1: return "0." + std::string(n, '0') + "1";            // an underflowing number
    case 2: return "1" + std::string(n, '0');                   // overflowing id
    default: return std::string(n, static_cast<char>('A' + Uniform(rng, 26)));  // a long word
  }
}

std::string LongLine(std::mt19937_64& rng) {
  // Mostly up to ~200 kB; now and then a line of 2 MB (a few per thousand inputs).
  const std::size_t n = Uniform(rng, 200) == 0 ? 2u << 20 : 1000 + Uniform(rng, 200000);
  switch (Uniform(rng, 3)) {
    case 0: return "EDGE_SE2 0 1 " + std::string(n, '1');
    case 1: {
      std::string line = "VERTEX_SE2";
      while (line.size() < n) line += " 1.5";
      return line;
    }
    default: {
      std::string line(n, ' ');
      for (char& c : line) c = static_cast<char>(Uniform(rng, 256));
      return line;
    }
  }
}

void MutateOnce(std::string& text, std::mt19937_64& rng) {
  static const unsigned char kControl[] = {0x00, 0x01, 0x07, 0x08, 0x09, 0x0b, 0x0c, 0x0d,
                                           0x1b, 0x7f, 0x80, 0x9b, 0xc3, 0xff, '\n', ' '};
  switch (Uniform(rng, 12)) {
    case 0:  // flip one bit
      if (!text.empty()) text[Uniform(rng, text.size())] ^= static_cast<char>(1u << Uniform(rng, 8));
      break;
    case 1:  // a control or high byte in place of one byte
      if (!text.empty()) text[Uniform(rng, text.size())] = static_cast<char>(kControl[Uniform(rng, sizeof kControl)]);
      break;
    case 2:
    case 3:  // an extreme or malformed number (the most common mutation)
      ReplaceToken(text, ExtremeTokens()[Uniform(rng, ExtremeTokens().size())], rng);
      break;
    case 4: {  // a small id or number, so that the structure changes but the line may still parse
      const std::size_t kind = Uniform(rng, 2);
      char buf[32];
      if (kind == 0) std::snprintf(buf, sizeof buf, "%zu", Uniform(rng, 7));
      else std::snprintf(buf, sizeof buf, "%.3f", std::uniform_real_distribution<double>(-2.0, 2.0)(rng));
      ReplaceToken(text, buf, rng);
      break;
    }
    case 5:  // truncate
      text.resize(text.empty() ? 0 : Uniform(rng, text.size()));
      break;
    case 6:
    case 7: {  // duplicate, remove or swap lines
      std::vector<std::string> lines = SplitLines(text);
      if (lines.empty()) break;
      const std::size_t a = Uniform(rng, lines.size()), b = Uniform(rng, lines.size());
      const std::size_t op = Uniform(rng, 3);
      if (op == 0) lines.insert(lines.begin() + static_cast<long>(b), lines[a]);
      else if (op == 1) lines.erase(lines.begin() + static_cast<long>(a));
      else std::swap(lines[a], lines[b]);
      text = JoinLines(lines);
      break;
    }
    case 8: {  // a very long line somewhere
      std::vector<std::string> lines = SplitLines(text);
      lines.insert(lines.begin() + static_cast<long>(Uniform(rng, lines.size() + 1)), LongLine(rng));
      text = JoinLines(lines);
      break;
    }
    case 9:  // another tag
      ReplaceToken(text, TagTokens()[Uniform(rng, TagTokens().size())], rng);
      break;
    case 10:  // a terminal escape inside the text
      text.insert(text.empty() ? 0 : Uniform(rng, text.size()), "\x1b]0;fuzz\x07\x1b[2J");
      break;
    default:  // a long token
      ReplaceToken(text, LongToken(rng), rng);
      break;
  }
}

bool Printable(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c <= 0x7e; });
}

/// Empty if `e` is a rejection of the documented form for an input of `num_lines` lines.
std::string CheckRejection(const ParseError& e, std::size_t num_lines) {
  const std::string what = e.what();
  const std::string shown = QuoteInput(what, 300);
  if (!Printable(what)) return "message has non-printable bytes: " + shown;
  if (what.size() > kMaxMessageLength) return "message of " + std::to_string(what.size()) + " characters: " + shown;
  const std::string prefix = std::string(kInputName) + ":";
  if (what.rfind(prefix, 0) != 0) return "message does not start with the input name: " + shown;
  std::size_t k = prefix.size(), line = 0;
  const std::size_t digits_begin = k;
  while (k < what.size() && what[k] >= '0' && what[k] <= '9') line = line * 10 + static_cast<std::size_t>(what[k++] - '0');
  if (k == digits_begin || what.compare(k, 11, ": expected ") != 0) return "message is not path:line: " + shown;
  if (line == 0 || line > num_lines + 1 || line != e.line()) {
    return "line " + std::to_string(line) + " (ParseError::line " + std::to_string(e.line()) + ") outside 1.." +
           std::to_string(num_lines + 1) + ": " + shown;
  }
  if (what.find(", found '") == std::string::npos || what.back() != '\'') return "no found '...' part: " + shown;
  return "";
}

bool FiniteRotation(const Matrix& R, int d) {
  if (R.rows() != d || R.cols() != d || !R.allFinite()) return false;
  return (R.transpose() * R - Matrix::Identity(d, d)).norm() < 1e-9 && std::abs(R.determinant() - 1.0) < 1e-9;
}

bool FinitePoses(const Poses& poses, int d) {
  return std::all_of(poses.begin(), poses.end(),
                     [d](const Pose& p) { return FiniteRotation(p.R, d) && p.t.size() == d && p.t.allFinite(); });
}

/// Empty if the graph's weights, measurements and estimate are finite and in the documented ranges.
std::string CheckGraph(const PoseGraph& graph) {
  const int d = graph.dim();
  if (d != 2 && d != 3) return "dimension " + std::to_string(d);
  if (graph.num_measurements() == 0 || graph.num_poses() < 2) return "an accepted graph without edges";
  for (const RelativeMeasurement& m : graph.measurements()) {
    const std::string at = " at line " + std::to_string(m.line);
    std::ostringstream weights;
    weights << "kappa " << m.kappa << ", tau " << m.tau << " (outside [" << kG2oMinWeight << ", " << kG2oMaxWeight
            << "])" << at;
    if (!(m.kappa >= kG2oMinWeight && m.kappa <= kG2oMaxWeight)) return weights.str();
    if (!(m.tau >= kG2oMinWeight && m.tau <= kG2oMaxWeight)) return weights.str();
    if (!FiniteRotation(m.R, d)) return "a measured rotation that is not a rotation" + at;
    if (m.t.size() != d || !m.t.allFinite() || m.t.cwiseAbs().maxCoeff() > kG2oMaxMagnitude)
      return "a measured translation out of range" + at;
  }
  if (graph.has_initial_estimate() && !FinitePoses(graph.initial_estimate(), d)) return "a non-finite initial estimate";
  return "";
}

std::string CheckEvaluation(const PoseGraph& graph, const Poses& poses, const char* which) {
  const EstimateEvaluation e = EvaluateEstimate(graph, poses, nullptr);
  if (!std::isfinite(e.cost) || !std::isfinite(e.gradnorm)) {
    std::ostringstream out;
    out << "non-finite evaluation of the " << which << ": cost " << e.cost << ", gradnorm " << e.gradnorm;
    return out.str();
  }
  return "";
}

std::size_t CountLines(const std::string& text) {
  // std::getline's count: a last line without '\n' counts, an empty text has none.
  std::size_t n = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
  if (!text.empty() && text.back() != '\n') ++n;
  return n;
}

}  // namespace

std::vector<std::string> SeedTexts() {
  return {ReadFile(asapp::testing::DataPath("tiny_2d.g2o")), ReadFile(asapp::testing::DataPath("tiny_3d.g2o")),
          EdgeOnly2d(), WithVertices3d(), SymbolKeys2d()};
}

std::string Mutate(const std::string& text, std::mt19937_64& rng) {
  std::string out = text;
  const std::size_t count = 1 + Uniform(rng, 4);
  for (std::size_t k = 0; k < count; ++k) MutateOnce(out, rng);
  return out;
}

std::mt19937_64 InputRng(std::uint64_t seed, std::uint64_t index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32)};
  return std::mt19937_64(seq);
}

Outcome CheckInput(const std::string& text, bool allow_unknown_tags) {
  Outcome o;
  const std::size_t num_lines = CountLines(text);
  G2oReadOptions options;
  options.allow_unknown_tags = allow_unknown_tags;
  options.warn = [&o](const std::string& w) {
    if (o.failure.empty() && (!Printable(w) || w.size() > kMaxMessageLength + 200 || w.rfind(kInputName, 0) != 0))
      o.failure = "bad warning: " + QuoteInput(w, 300);
  };
  PoseGraph graph;
  try {
    std::istringstream in(text);
    graph = ReadG2o(in, kInputName, options);
  } catch (const ParseError& e) {
    if (o.failure.empty()) o.failure = CheckRejection(e, num_lines);
    return o;
  } catch (const std::exception& e) {
    o.failure = std::string("rejected with something other than a ParseError: ") + QuoteInput(e.what(), 300);
    return o;
  }
  o.accepted = true;
  if (!o.failure.empty()) return o;
  if ((o.failure = CheckGraph(graph)).size() > 0) return o;

  // What `asapp eval GRAPH GRAPH` computes: the estimate read back from the same text, its cost.
  const Poses start = graph.has_initial_estimate() ? graph.initial_estimate()
                                                   : Poses(graph.num_poses(), Pose::Identity(graph.dim()));
  if ((o.failure = CheckEvaluation(graph, start, "initial estimate")).size() > 0) return o;
  try {
    std::istringstream in(text);
    const Poses estimate = ReadG2oEstimate(in, kInputName, graph);
    if (!FinitePoses(estimate, graph.dim())) {
      o.failure = "a non-finite estimate";
      return o;
    }
    if ((o.failure = CheckEvaluation(graph, estimate, "estimate")).size() > 0) return o;
  } catch (const ParseError& e) {
    if ((o.failure = CheckRejection(e, num_lines)).size() > 0) return o;
  } catch (const std::exception& e) {
    o.failure = std::string("estimate rejected with something other than a ParseError: ") + QuoteInput(e.what(), 300);
    return o;
  }

  // The chordal start of `asapp solve` and `asapp certify`: it may report a numerical failure but
  // must not crash; its poses are counted when finite.
  const std::optional<Poses> chordal = ChordalInitialization(graph.dim(), graph.num_poses(), graph.measurements());
  o.chordal_ok = chordal && FinitePoses(*chordal, graph.dim());
  return o;
}

}  // namespace asapp::fuzz
