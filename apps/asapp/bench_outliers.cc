// `asapp bench outliers`: plant outliers in benchmark graphs (graph/outliers.h), run each
// rejection method as a child asapp process on the corrupted graph, and score its rejections and
// its trajectory against the certified solution of the graph without the planted edges.
// Each child has its own time limit (killed at limit + grace) and its own peak RSS (wait4).
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/common/errors.h"
#include "asapp/common/quote.h"
#include "asapp/geometry/alignment.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/odometry.h"
#include "asapp/graph/outliers.h"
#include "asapp/graph/partition.h"
#include "asapp/problem/evaluation.h"
#include "asapp/solver/certifying_solver.h"
#include "bench_commands.h"
#include "bench_common.h"
#include "bench_outliers.h"
#include "cli_common.h"

namespace asapp::cli {
namespace {

namespace fs = std::filesystem;

constexpr double kRejectedBelow = 0.5;  // an edge whose final weight is below this counts as rejected

/// A benchmark graph as read from DIR.
struct GraphCase {
  std::string stem, path;
  PoseGraph graph;
  std::size_t closures = 0;
  int robots = 0;  // team of the solve methods on this graph
};

/// The certified solution of a graph without its planted edges.
struct Reference {
  Poses poses;
  double f_star = kNoValue;
  bool certified = false;
  std::string termination;
  double seconds = 0.0;
};

/// One graph x fraction x seed: the corrupted graph, the clean one and its reference.
struct Trial {
  const GraphCase* g = nullptr;
  double fraction = 0.0;
  int seed = 0;
  PlantedOutliers planted;
  PoseGraph clean;                        // the corrupted graph minus its planted edges
  std::shared_ptr<const Reference> reference;
  std::string name;                       // e.g. CSAIL_p0.20_s1, names the files under DIR/work
  std::string g2o;                        // the corrupted graph as written for the children
};

std::string StemOf(const std::string& name) {
  std::string s = fs::path(name).filename().string();
  if (s.size() > 4 && s.compare(s.size() - 4, 4, ".g2o") == 0) s.resize(s.size() - 4);
  return s;
}

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// `name` itself when it holds a '/', else the first executable of that name on PATH ("" if none).
std::string FindExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return "";
}

// `name` resolved as FindExecutable does, or InvalidInput naming `flag` and what needs it.
std::string RequireExecutable(const std::string& name, const std::string& flag, const std::string& needed_by) {
  const std::string found = FindExecutable(name);
  if (found.empty())
    throw InvalidInput(flag + ": '" + QuoteInput(name) + "' is not an executable (nor on PATH); " + needed_by);
  return found;
}

void CheckOptions(const OutlierBenchOptions& o) {
  for (double f : o.fractions)
    if (!(f >= 0.0 && f <= 1.0)) throw InvalidInput("--fractions: expected values in [0, 1], found '" + Fmt(f, "%g") + "'");
  if (o.fractions.empty()) throw InvalidInput("--fractions: expected at least one fraction");
  const std::vector<std::string> known = {"none", "certify-gnc", "async-gnc", "async-gnc-mpi", "gtsam-gnc"};
  std::string names;
  for (const std::string& k : known) names += (names.empty() ? "" : ", ") + k;
  if (o.methods.empty()) throw InvalidInput("--methods: expected at least one of " + names);
  for (const std::string& m : o.methods)
    if (std::find(known.begin(), known.end(), m) == known.end())
      throw InvalidInput("--methods: expected one of " + names + ", found '" + QuoteInput(m) + "'");
  if (o.graphs.empty()) throw InvalidInput("--graphs: expected at least one graph name");
}

/// The graphs of --graphs found in DIR; a missing one is skipped with a message.
std::vector<GraphCase> FindGraphs(const OutlierBenchOptions& o, const std::string& dir) {
  std::vector<GraphCase> graphs;
  for (const std::string& name : o.graphs) {
    const std::string stem = StemOf(name), path = dir + "/" + stem + ".g2o";
    if (!fs::is_regular_file(path)) {
      BenchLog("skip " + stem + ": no " + stem + ".g2o in " + dir);
      continue;
    }
    GraphCase g;
    g.stem = stem;
    g.path = fs::absolute(path).string();
    g.graph = ReadG2o(path);
    const std::vector<bool> odometry = OdometryMask(g.graph);
    g.closures = static_cast<std::size_t>(std::count(odometry.begin(), odometry.end(), false));
    g.robots = o.robots;
    std::string team = std::to_string(g.robots) + " robots";
    if (g.graph.HasSymbolKeys()) {
      g.robots = PartitionGraph(g.graph, 0).num_robots;
      team = std::to_string(g.robots) + " robots (one per symbol-key letter)";
    }
    BenchLog(stem + ": " + std::to_string(g.graph.num_poses()) + " poses, " + std::to_string(g.graph.num_measurements()) +
             " edges, " + std::to_string(g.closures) + " loop closures; solve teams of " + team);
    graphs.push_back(std::move(g));
  }
  if (graphs.empty()) throw InvalidInput("nothing to run: none of the --graphs is in '" + dir + "'");
  return graphs;
}

std::shared_ptr<const Reference> SolveReference(const Trial& t, double time_limit) {
  CertifyOptions options;
  options.time_limit_s = time_limit;
  const CertifySummary s = SolveCertified(t.clean, options);
  auto r = std::make_shared<Reference>();
  r->poses = s.poses;
  r->f_star = s.poses.empty() ? kNoValue : s.f_star;
  r->certified = s.certified;
  r->termination = CertifyTerminationName(s.termination);
  r->seconds = s.seconds;
  BenchLog("  reference of " + t.name + " (" + std::to_string(t.clean.num_measurements()) + " edges): " + r->termination +
           ", f* " + Fmt(r->f_star, "%.8g") + ", " + Fmt(r->seconds, "%.2f") + " s" + (s.message.empty() ? "" : " (" + s.message + ")"));
  return r;
}

/// Plants the outliers and writes the corrupted graph; throws InvalidInput when planting fails.
Trial MakeTrial(const GraphCase& g, double fraction, int seed, const std::string& work) {
  Trial t;
  t.g = &g;
  t.fraction = fraction;
  t.seed = seed;
  t.name = g.stem + "_p" + Fmt(fraction, "%.2f") + "_s" + std::to_string(seed);
  t.planted = PlantOutliers(g.graph, fraction, static_cast<std::uint64_t>(seed));
  Measurements kept;
  const Measurements& ms = t.planted.graph.measurements();
  std::vector<bool> is_planted(ms.size(), false);
  for (std::size_t e : t.planted.planted) is_planted[e] = true;
  for (std::size_t e = 0; e < ms.size(); ++e)
    if (!is_planted[e]) kept.push_back(ms[e]);
  t.clean = PoseGraph(g.graph.dim(), g.graph.ids(), std::move(kept));
  if (t.clean.NumConnectedComponents() != 1)
    throw InvalidInput("the graph without the planted edges is disconnected, so it has no reference solution");
  t.g2o = work + "/" + t.name + ".g2o";
  WriteG2o(t.g2o, t.planted.graph);
  return t;
}

/// Reads the `weight` column of a method's outliers.csv (by header name) into a rejection mask,
/// checking one row per edge of `graph` in its order.
std::vector<bool> ReadRejections(const std::string& path, const PoseGraph& graph) {
  std::stringstream in(ReadTextFile(path));
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + " is empty");
  const std::vector<std::string> header = SplitComma(line);
  const auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(path + ": no column '" + name + "' in '" + QuoteInput(line) + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t ci = column("i"), cj = column("j"), cw = column("weight");
  const Measurements& ms = graph.measurements();
  std::vector<bool> rejected;
  while (std::getline(in, line)) {
    if (Trim(line).empty()) continue;
    const std::vector<std::string> f = SplitComma(line);
    const std::size_t e = rejected.size();
    if (f.size() != header.size() || e >= ms.size())
      throw std::runtime_error(path + ":" + std::to_string(e + 2) + ": expected one row of " + std::to_string(header.size()) +
                               " cells per edge, found '" + QuoteInput(line) + "'");
    const std::string a = std::to_string(graph.id(ms[e].i)), b = std::to_string(graph.id(ms[e].j));
    if (!((f[ci] == a && f[cj] == b) || (f[ci] == b && f[cj] == a)))
      throw std::runtime_error(path + ":" + std::to_string(e + 2) + ": expected edge " + a + "-" + b + ", found '" + QuoteInput(line) + "'");
    rejected.push_back(std::stod(f[cw]) < kRejectedBelow);
  }
  if (rejected.size() != ms.size())
    throw std::runtime_error(path + ": " + std::to_string(rejected.size()) + " rows for " + std::to_string(ms.size()) + " edges");
  return rejected;
}

double JsonNumberOr(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNoValue;
}

/// Fills the row from a finished run's DIR/summary.json, solution.g2o and (robust methods) outliers.csv.
void ScoreRun(const Trial& t, const std::string& dir, OutlierRunRow& row) {
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir + "/summary.json"));
  row.termination = s.value("termination", std::string());
  row.gnc_termination = s.value("gnc_termination", std::string());
  row.total_updates = JsonNumberOr(s, "total_updates");
  row.gnc_stages = JsonNumberOr(s, "gnc_stages");
  const Measurements& ms = t.planted.graph.measurements();
  const std::vector<bool> rejected = row.method == "none" ? std::vector<bool>(ms.size(), false)
                                                          : ReadRejections(dir + "/outliers.csv", t.planted.graph);
  ScoreRejection(rejected, t.planted.planted, row);
  const Reference& ref = *t.reference;
  if (ref.poses.empty()) return;
  const Poses estimate = ReadG2oEstimate(dir + "/solution.g2o", t.planted.graph);
  const TrajectoryErrors e = ComputeTrajectoryErrors(estimate, ref.poses);
  row.rotation_rmse_deg = e.rotation_rmse_deg;
  row.translation_rmse_m = e.translation_rmse_m;
  row.inlier_cost = MleCost(t.clean, estimate);
  if (std::isfinite(ref.f_star) && ref.f_star != 0.0) row.inlier_rel_gap = (row.inlier_cost - ref.f_star) / ref.f_star;
}

std::vector<std::string> ChildArgs(const OutlierBenchOptions& o, const Trial& t, const std::string& method,
                                   const std::string& exe, const std::string& dir) {
  const std::string limit = Fmt(o.time_limit, "%.17g");
  if (method == "certify-gnc")
    return {exe, "certify", t.g2o, "--robust", "gnc-tls", "--time-limit", limit, "--out", dir, "--quiet"};
  if (method == "gtsam-gnc") return {o.python, o.gtsam_peer, t.g2o, "--out", dir};  // killed at the limit + grace
  std::vector<std::string> args = {exe,  "solve",       t.g2o, "--robots", std::to_string(t.g->robots), "--time-limit",
                                   limit, "--out", dir,   "--quiet",  "--seed", std::to_string(t.seed)};
  if (method == "async-gnc" || method == "async-gnc-mpi") {
    args.push_back("--robust");
    args.push_back("gnc-tls");
  }
  if (method == "async-gnc-mpi") {
    args.insert(args.end(), {"--transport", "mpi"});
    args.insert(args.begin(), {o.mpiexec, "-n", std::to_string(t.g->robots)});
  }
  return args;  // none: the default solve (its --robust default is none)
}

OutlierRunRow BlankRow(const Trial& t, const std::string& method) {
  OutlierRunRow row;
  row.graph = t.g->stem;
  row.poses = t.g->graph.num_poses();
  row.edges = t.g->graph.num_measurements();
  row.closures = t.g->closures;
  row.robots = method == "certify-gnc" || method == "gtsam-gnc" ? 1 : t.g->robots;
  row.fraction = t.fraction;
  row.seed = t.seed;
  row.method = method;
  row.planted = t.planted.planted.size();
  return row;
}

/// The last few lines of a child's log, for progress messages.
std::string LogTail(const std::string& log) {
  std::string text = Trim(ReadTextFile(log));
  if (text.size() > 400) text = "..." + text.substr(text.size() - 400);
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

OutlierRunRow RunMethod(const OutlierBenchOptions& o, const Trial& t, const std::string& method, const std::string& exe,
                        const std::string& work) {
  OutlierRunRow row = BlankRow(t, method);
  const Reference& ref = *t.reference;
  row.reference_f_star = ref.f_star;
  row.reference_certified = ref.certified ? 1 : 0;
  row.reference_s = ref.seconds;
  const std::string dir = work + "/" + t.name + "_" + method, log = dir + ".log";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const ChildOutcome child = RunChildProcess(ChildArgs(o, t, method, exe, dir), log, o.time_limit + o.grace);
  row.exit_code = child.ExitCode();
  row.wall_s = child.wall_s;
  row.peak_rss_mb = child.rss_mb;
  const std::string tail = LogTail(log);
  if (child.killed) {
    row.status = "timeout";
    row.error = "killed after " + Fmt(o.time_limit + o.grace, "%g") + " s";
  } else if (row.exit_code == kExitBadInput &&
             (tail.find("--robust") != std::string::npos || tail.find("gtsam Python package") != std::string::npos)) {
    row.status = "unsupported";
    row.error = tail;
  } else if (!fs::exists(dir + "/summary.json") || !fs::exists(dir + "/solution.g2o")) {
    row.status = "failed";
    row.error = "exit " + std::to_string(row.exit_code) + ", no solution: " + tail;
  } else {
    row.status = row.exit_code == kExitSuccess ? "ok" : "failed";
    if (row.exit_code != kExitSuccess) row.error = "exit " + std::to_string(row.exit_code) + ": " + tail;
    try {
      ScoreRun(t, dir, row);
    } catch (const std::exception& e) {
      row.status = "failed";
      row.error = std::string("unreadable outputs: ") + e.what();
    }
    if (row.status == "ok" && (row.termination == "time_limit" || row.gnc_termination == "time_limit"))
      row.status = "time_limit";  // stopped itself at --time-limit: scored, but not finished
  }
  if (!o.keep_runs) {
    fs::remove_all(dir);
    fs::remove(log);
  }
  return row;
}

std::string Num(double v, const char* format) { return std::isfinite(v) ? Fmt(v, format) : std::string("-"); }

std::string ProgressLine(const OutlierRunRow& r) {
  std::ostringstream s;
  s << r.status;
  if (!r.termination.empty()) s << " (" << r.termination << (r.gnc_termination.empty() ? "" : ", gnc " + r.gnc_termination) << ')';
  s << ", planted " << r.planted << ", rejected " << Num(r.rejected, "%.0f") << " (precision " << Num(r.precision, "%.3f")
    << ", recall " << Num(r.recall, "%.3f") << "), RMSE " << Num(r.rotation_rmse_deg, "%.3g") << " deg / "
    << Num(r.translation_rmse_m, "%.3g") << " m, inlier gap " << Num(r.inlier_rel_gap, "%.2g") << ", "
    << Num(r.wall_s, "%.1f") << " s, " << Num(r.peak_rss_mb, "%.0f") << " MB";
  if (!r.error.empty()) s << " [" << r.error << ']';
  return s.str();
}

/// Rows of status plant_failed for every method of a trial that could not be set up.
void RecordPlantFailure(const OutlierBenchOptions& o, const GraphCase& g, double fraction, int seed, const std::string& why,
                        std::vector<OutlierRunRow>& rows) {
  BenchLog("  " + g.stem + " p=" + Fmt(fraction, "%g") + " seed " + std::to_string(seed) + ": not run: " + why);
  Trial t;
  t.g = &g;
  t.fraction = fraction;
  t.seed = seed;
  for (const std::string& m : o.methods) {
    OutlierRunRow row = BlankRow(t, m);
    row.status = "plant_failed";
    row.error = why;
    rows.push_back(row);
  }
}

/// Every method on every trial of one graph, appended to `rows` (outliers.csv rewritten after each trial).
void RunGraph(const OutlierBenchOptions& o, const GraphCase& g, const std::string& exe, const std::string& work,
              std::size_t total, std::vector<OutlierRunRow>& rows) {
  std::shared_ptr<const Reference> unplanted;  // the reference of a trial with nothing planted is the graph's own
  for (double fraction : o.fractions) {
    for (int seed = 1; seed <= o.seeds; ++seed) {
      Trial t;
      try {
        t = MakeTrial(g, fraction, seed, work);
      } catch (const InvalidInput& e) {
        RecordPlantFailure(o, g, fraction, seed, e.what(), rows);
        continue;
      }
      BenchLog(t.name + ": " + std::to_string(t.planted.planted.size()) + " of " + std::to_string(g.closures) +
               " loop closures replaced by random edges");
      if (t.planted.planted.empty() && unplanted) {
        t.reference = unplanted;
      } else {
        t.reference = SolveReference(t, o.reference_time_limit);
        if (t.planted.planted.empty()) unplanted = t.reference;
      }
      for (const std::string& m : o.methods) {
        BenchLog("[" + std::to_string(rows.size() + 1) + "/" + std::to_string(total) + "] " + t.name + " " + m + " ...");
        rows.push_back(RunMethod(o, t, m, exe, work));
        BenchLog("  " + t.name + " " + m + ": " + ProgressLine(rows.back()));
      }
      if (!o.keep_runs) fs::remove(t.g2o);
      WriteBenchFile(o.out, "outliers.csv", OutlierRunsCsv(rows));
    }
  }
}

int RunOutlierBench(OutlierBenchOptions& o) {
  if (o.out.empty()) o.out = "asapp-bench/outliers";
  CheckOptions(o);
  if (std::find(o.methods.begin(), o.methods.end(), "gtsam-gnc") != o.methods.end()) {
    o.python = RequireExecutable(o.python, "--python", "gtsam-gnc runs the peer script with it");
    if (!fs::is_regular_file(o.gtsam_peer))
      throw InvalidInput("--gtsam-peer: no such file '" + QuoteInput(o.gtsam_peer) +
                         "' (the repository's scripts/gtsam-gnc-peer.py; run from the repository or give its path)");
    o.gtsam_peer = fs::absolute(o.gtsam_peer).string();
  }
  if (std::find(o.methods.begin(), o.methods.end(), "async-gnc-mpi") != o.methods.end()) {
    o.mpiexec = RequireExecutable(o.mpiexec, "--mpiexec",
                                  "async-gnc-mpi needs an MPI launcher (Debian: apt-get install openmpi-bin)");
    // Open MPI on one workstation: more ranks than cores, the shared-memory RMA component, and
    // (as root, e.g. in a container) run-as-root; a launcher of another MPI ignores them, and a
    // value the user set wins.
    setenv("OMPI_MCA_rmaps_base_oversubscribe", "1", 0);
    if (geteuid() == 0) {
      setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 0);
      setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 0);
    }
  }
  const std::string dir = ResolveDatasetsDir(o.datasets);
  const std::vector<GraphCase> graphs = FindGraphs(o, dir);
  const std::string exe = SelfExecutable(), work = o.out + "/work";
  fs::create_directories(work);
  const std::size_t total = graphs.size() * o.fractions.size() * static_cast<std::size_t>(o.seeds) * o.methods.size();
  BenchLog(std::to_string(total) + " runs of up to " + Fmt(o.time_limit, "%g") + " s each (killed at +" + Fmt(o.grace, "%g") +
           " s); outputs in " + o.out);
  std::vector<OutlierRunRow> rows;
  for (const GraphCase& g : graphs) RunGraph(o, g, exe, work, total, rows);
  if (!o.keep_runs) fs::remove_all(work);
  WriteOutlierReport(o, rows);
  return kExitSuccess;
}

}  // namespace

void RegisterBenchOutliersCommand(CLI::App& bench, CommandBody& body) {
  auto o = std::make_shared<OutlierBenchOptions>();
  CLI::App* cmd = bench.add_subcommand("outliers", "Outlier rejection on graphs with planted outliers: precision, recall, RMSE");
  cmd->footer(
      "For each graph, fraction p and seed k, p of the graph's loop closures are replaced by random edges\n"
      "(PlantOutliers, seed k); each method then runs as a child asapp on that corrupted graph:\n"
      "  none         asapp solve G --robots R               (no rejection: the outliers stay in)\n"
      "  certify-gnc  asapp certify G --robust gnc-tls       (centralized GNC-TLS, certified stages)\n"
      "  async-gnc    asapp solve G --robots R --robust gnc-tls  (distributed; 'unsupported' where the\n"
      "               solve command does not accept --robust yet)\n"
      "  async-gnc-mpi  the same with one robot per MPI rank: MPIEXEC -n R asapp solve G --robots R\n"
      "               --robust gnc-tls --transport mpi (not in the default set)\n"
      "  gtsam-gnc    PYTHON scripts/gtsam-gnc-peer.py G (GTSAM's GncOptimizer, TLS, centralized; an\n"
      "               optional peer: 'unsupported' without the gtsam Python package; not in the default set)\n"
      "An edge counts as rejected when its final weight is < 0.5. precision = planted among rejected /\n"
      "rejected, recall = planted among rejected / planted (empty when the denominator is 0). RMSEs\n"
      "(after a rigid alignment, as `asapp eval`) and the inlier gap are against the certified solution\n"
      "of the corrupted graph without its planted edges (computed here once per graph x p x seed):\n"
      "inlier gap = (cost of the non-planted edges at the method's solution - f*) / f*.\n"
      "Every run gets --time-limit (status time_limit when it stops itself there) and is killed at\n"
      "time-limit + grace (status timeout).\n"
      "Writes DIR/outliers.csv (one row per graph x p x seed x method), outliers_summary.csv (medians\n"
      "over seeds), outliers.md and outliers.png (translation RMSE and recall against p).\n"
      "The full default set takes many hours; restrict it for a first look.\n\n"
      "Examples:\n"
      "  asapp bench outliers --datasets $ASAPP_DATASETS --out results/outliers\n"
      "  asapp bench outliers --datasets $ASAPP_DATASETS --graphs CSAIL,intel --fractions 0,0.1,0.2 --seeds 1 \\\n"
      "      --methods none,certify-gnc");
  cmd->add_option("--datasets", o->datasets, "Folder of the *.g2o graphs (default $ASAPP_DATASETS)");
  cmd->add_option("--out", o->out, "Output directory (default asapp-bench/outliers)");
  cmd->add_option("--graphs", o->graphs, "Graphs to run (file stems in the folder; missing ones are skipped)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--fractions", o->fractions, "Fractions of the loop closures to replace, each in [0, 1]")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Seeds 1..N per fraction (planting and solve --seed)")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  cmd->add_option("--methods", o->methods, "Methods: none, certify-gnc, async-gnc, async-gnc-mpi, gtsam-gnc")->delimiter(',')->capture_default_str();
  cmd->add_option("--robots", o->robots, "Team size of the solve methods (graphs with symbol keys: one per letter)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--time-limit", o->time_limit, "Seconds per run (passed to the child)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--grace", o->grace, "Seconds past --time-limit before a run is killed")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--reference-time-limit", o->reference_time_limit, "Seconds for each reference solve (in-process)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--mpiexec", o->mpiexec, "MPI launcher of async-gnc-mpi")->capture_default_str();
  cmd->add_option("--python", o->python, "Python interpreter of gtsam-gnc (needs the gtsam package)")->capture_default_str();
  cmd->add_option("--gtsam-peer", o->gtsam_peer, "The peer script of gtsam-gnc")->capture_default_str();
  cmd->add_flag("--keep-runs", o->keep_runs, "Keep the corrupted graphs and each run's outputs under DIR/work");
  cmd->add_flag("--no-plots", o->no_plots, "Write CSVs and Markdown only");
  cmd->callback([o, &body] { body = [o] { return RunOutlierBench(*o); }; });
}

}  // namespace asapp::cli
