// `asapp bench scale`: how asapp scales with graph size and team size (docs/RESULTS.md "Scale").
// Every run is a child `asapp solve` process with the solve defaults, so that its peak resident
// memory is its own (wait4); the metrics come from the child's summary.json and trace.csv
// (docs/INTERFACES.md "Outputs of solve").
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/quote.h"
#include "asapp/common/statistics.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "bench_commands.h"
#include "bench_common.h"
#include "cli_common.h"

namespace asapp::cli {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::array<double, 3> kThresholds = {1e-1, 1e-2, 1e-3};
// The target per run: global gradnorm <= 1e-2 and relative lifted gap <= 1e-5 at once.
constexpr double kTargetGradnorm = 1e-2, kTargetRelativeGap = 1e-5;
constexpr std::array<const char*, 3> kThresholdNames = {"1e-1", "1e-2", "1e-3"};
constexpr int kMinSimPosesPerRobot = 4;  // sim teams with fewer poses per robot are skipped

struct ScaleOptions {
  BenchCommonOptions common;
  std::string datasets;
  std::vector<std::string> graphs;  // stems; empty = every *.g2o
  std::vector<int> robots = {3, 5, 8, 16};
  std::vector<int> sim_robots = {32, 64, 128};
  bool no_sim = false;
  bool sim_refine = false;  // sim runs with --refine rtr (the rounds in virtual time)
  int runs = 3;
  double time_limit = 60.0;
  std::string f_star_file;
};

struct GraphInfo {
  std::string stem, path;
  std::size_t poses = 0, edges = 0;
  int key_robots = 0;  // robots named by the graph's symbol keys (the only team size it allows); 0 = any
  std::optional<double> f_star;
};

struct ScaleJob {
  const GraphInfo* graph = nullptr;
  std::string transport;  // threads | sim
  int robots = 0;
  int run = 0;            // 1..runs, also the solve's --seed
};

struct RunRecord {
  ScaleJob job;
  int exit_code = -1;
  std::string termination;                 // summary.json's, else how the child ended
  std::array<double, 3> to_threshold{};   // seconds (init included) to each gradnorm threshold; inf = not reached
  double to_target = kInf;                 // seconds (init included) to kTargetGradnorm with kTargetRelativeGap
  double final_gradnorm = kNaN, rel_gap = kNaN, updates = kNaN, messages = kNaN, bytes = kNaN;
  double refine_tcg = kNaN;                // tCG iterations of the team refinement in rounds (0: none)
  double init_s = kNaN, optimize_s = kNaN, wall_s = kNaN, rss_mb = kNaN;
  std::string error;                       // the child's stderr when it failed
};

std::string Cell(double v, const char* format = "%.6g") { return std::isfinite(v) ? Fmt(v, format) : ""; }

std::string StemOf(std::string name) {
  name = fs::path(name).filename().string();
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".g2o") == 0) name.resize(name.size() - 4);
  return name;
}

std::string Trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::optional<double> ParseNumber(const std::string& text) {
  const std::string t = Trim(text);
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// f* per graph stem from a markdown table with a column whose header starts with "f*" (the first
/// column names the file, as in the benchmark folder's README.md), or from lines `NAME F` / `NAME,F`.
/// `strict` (a file the user named) turns an unreadable line into InvalidInput.
std::map<std::string, double> ParseFStarTable(const std::string& path, bool strict) {
  std::ifstream in(path);
  if (!in) throw InvalidInput("cannot read f* file '" + QuoteInput(path, 1024) + "'");
  std::map<std::string, double> table;
  int f_column = -1, line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t[0] == '|') {
      std::vector<std::string> cells;
      std::stringstream ss(t.substr(1));
      for (std::string c; std::getline(ss, c, '|');) cells.push_back(Trim(c));
      for (std::size_t k = 0; k < cells.size() && f_column < 0; ++k)
        if (cells[k].rfind("f*", 0) == 0) f_column = static_cast<int>(k);
      if (f_column < 0 || cells.size() <= static_cast<std::size_t>(f_column)) continue;
      const auto v = ParseNumber(cells[static_cast<std::size_t>(f_column)]);
      if (v && !cells[0].empty()) table[StemOf(cells[0])] = *v;
      continue;
    }
    std::string name, value;
    std::stringstream ss(t);
    if (t.find(',') != std::string::npos) {
      std::getline(ss, name, ',');
      std::getline(ss, value);
    } else {
      ss >> name >> value;
    }
    const auto v = ParseNumber(value);
    if (v) {
      table[StemOf(Trim(name))] = *v;
    } else if (strict) {
      throw InvalidInput(path + ":" + std::to_string(line_no) + ": expected 'NAME F' or 'NAME,F', found '" + QuoteInput(t) + "'");
    }
  }
  return table;
}

/// The graphs of DIR (sorted by poses), restricted to --graphs, with their f* where known.
std::vector<GraphInfo> FindGraphs(const ScaleOptions& o, const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".g2o") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InvalidInput("no *.g2o graphs in '" + dir + "' (--datasets names a folder of g2o files)");
  for (const std::string& want : o.graphs) {
    const bool found = std::any_of(files.begin(), files.end(), [&](const std::string& f) { return StemOf(f) == StemOf(want); });
    if (!found) throw InvalidInput("--graphs: no " + StemOf(want) + ".g2o in '" + dir + "'");
  }
  std::map<std::string, double> f_star;
  if (fs::exists(dir + "/README.md")) f_star = ParseFStarTable(dir + "/README.md", false);
  if (!o.f_star_file.empty())
    for (const auto& [name, v] : ParseFStarTable(o.f_star_file, true)) f_star[name] = v;
  std::vector<GraphInfo> graphs;
  for (const std::string& f : files) {
    const std::string stem = StemOf(f);
    if (!o.graphs.empty() &&
        std::none_of(o.graphs.begin(), o.graphs.end(), [&](const std::string& g) { return StemOf(g) == stem; }))
      continue;
    const PoseGraph graph = ReadG2o(f);
    GraphInfo g{stem, fs::absolute(f).string(), graph.num_poses(), graph.num_measurements(), 0, std::nullopt};
    if (graph.HasSymbolKeys()) g.key_robots = PartitionGraph(graph, 0).num_robots;
    if (f_star.count(stem)) g.f_star = f_star.at(stem);
    BenchLog(stem + ": " + std::to_string(g.poses) + " poses, " + std::to_string(g.edges) + " edges, f* " +
             (g.f_star ? Fmt(*g.f_star, "%.6f") : std::string("unknown")));
    graphs.push_back(g);
  }
  std::stable_sort(graphs.begin(), graphs.end(), [](const GraphInfo& a, const GraphInfo& b) { return a.poses < b.poses; });
  return graphs;
}

/// Why a team of `robots` on `transport` does not run on `g`, or "" when it does.
std::string SkipReason(const GraphInfo& g, const std::string& transport, int robots) {
  if (g.key_robots != 0 && robots != g.key_robots)
    return "its symbol keys name " + std::to_string(g.key_robots) + " robots";
  if (static_cast<std::size_t>(robots) > g.poses) return "fewer poses than robots";
  if (transport == "sim" && g.poses < static_cast<std::size_t>(kMinSimPosesPerRobot * robots))
    return "fewer than " + std::to_string(kMinSimPosesPerRobot) + " poses per robot";
  return "";
}

std::vector<ScaleJob> MakePlan(const ScaleOptions& o, const std::vector<GraphInfo>& graphs) {
  std::vector<ScaleJob> plan;
  for (const GraphInfo& g : graphs) {
    const std::vector<std::pair<std::string, std::vector<int>>> teams_of = {{"threads", o.robots}, {"sim", o.sim_robots}};
    for (const auto& [transport, teams] : teams_of) {
      for (int robots : teams) {
        const std::string why = SkipReason(g, transport, robots);
        if (!why.empty()) {
          BenchLog("skip " + g.stem + " " + transport + " " + std::to_string(robots) + " robots: " + why);
          continue;
        }
        for (int run = 1; run <= o.runs; ++run) plan.push_back({&g, transport, robots, run});
      }
    }
  }
  return plan;
}

double JsonDouble(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : kNaN;
}

/// Fills `r` from DIR/summary.json and DIR/trace.csv of a finished solve.
void ReadRunOutputs(const std::string& dir, RunRecord& r) {
  const nlohmann::json s = nlohmann::json::parse(ReadTextFile(dir + "/summary.json"));
  r.termination = s.value("termination", std::string("unknown"));
  r.final_gradnorm = JsonDouble(s, "gradnorm");
  r.updates = JsonDouble(s, "total_updates");
  r.refine_tcg = s.contains("refine") ? JsonDouble(s["refine"], "tcg_iterations") : 0.0;
  const double gap = JsonDouble(s, "optimality_gap"), f_star = JsonDouble(s, "f_star");
  if (std::isfinite(gap) && std::isfinite(f_star) && f_star != 0.0) r.rel_gap = gap / f_star;
  if (s.contains("seconds")) {
    r.init_s = JsonDouble(s["seconds"], "init");
    r.optimize_s = JsonDouble(s["seconds"], "optimize");
  }
  std::vector<double> messages, bytes;
  for (const nlohmann::json& robot : s.value("robots", nlohmann::json::array())) {
    messages.push_back(JsonDouble(robot, "messages_sent"));
    bytes.push_back(JsonDouble(robot, "bytes_sent"));
  }
  if (!messages.empty()) {
    r.messages = Median(messages);
    r.bytes = Median(bytes);
  }
  r.to_threshold.fill(kInf);
  std::ifstream trace(dir + "/trace.csv");
  std::string line;
  std::getline(trace, line);  // time_s,updates,lifted_cost,gradnorm,lifted_gap
  const double init = std::isfinite(r.init_s) ? r.init_s : 0.0;
  while (std::getline(trace, line)) {
    std::stringstream ss(line);
    std::string time, updates, cost, gradnorm, gap;
    std::getline(ss, time, ',');
    std::getline(ss, updates, ',');
    std::getline(ss, cost, ',');
    std::getline(ss, gradnorm, ',');
    std::getline(ss, gap, ',');
    const auto t = ParseNumber(time), g = ParseNumber(gradnorm), lifted_gap = ParseNumber(gap);
    if (!t || !g) continue;
    for (std::size_t k = 0; k < kThresholds.size(); ++k)
      if (*g <= kThresholds[k] && !std::isfinite(r.to_threshold[k])) r.to_threshold[k] = *t + init;
    if (lifted_gap && std::isfinite(f_star) && f_star != 0.0 && *g <= kTargetGradnorm &&
        *lifted_gap <= kTargetRelativeGap * std::abs(f_star) && !std::isfinite(r.to_target))
      r.to_target = *t + init;
  }
}

RunRecord RunOne(const ScaleOptions& o, const ScaleJob& job, const std::string& exe, const std::string& tmp) {
  RunRecord r;
  r.job = job;
  r.to_threshold.fill(kInf);
  const std::string dir = tmp + "/run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<std::string> args = {exe, "solve", job.graph->path, "--robots", std::to_string(job.robots), "--transport",
                                   job.transport, "--time-limit", Fmt(o.time_limit, "%.17g"), "--out", dir, "--quiet",
                                   "--seed", std::to_string(job.run)};
  if (job.transport == "sim" && o.sim_refine) {
    args.push_back("--refine");
    args.push_back("rtr");
  }
  if (job.graph->f_star) {
    args.push_back("--f-star");
    args.push_back(Fmt(*job.graph->f_star, "%.17g"));
  }
  const ChildOutcome child = RunChildProcess(args, tmp + "/solve.log");
  const int status = child.status;
  r.rss_mb = child.rss_mb;
  r.wall_s = child.wall_s;
  r.exit_code = child.ExitCode();
  if (fs::exists(dir + "/summary.json")) {
    try {
      ReadRunOutputs(dir, r);
    } catch (const std::exception& e) {
      r.error = std::string("unreadable outputs: ") + e.what();
    }
  } else {
    r.termination = WIFEXITED(status) ? "exit " + std::to_string(r.exit_code) : "signal " + std::to_string(WTERMSIG(status));
  }
  if (r.exit_code != 0 && r.error.empty()) r.error = Trim(ReadTextFile(tmp + "/solve.log"));
  fs::remove_all(dir);
  return r;
}

std::string ProgressLine(std::size_t k, std::size_t n, const RunRecord& r) {
  std::ostringstream s;
  s << '[' << k << '/' << n << "] " << r.job.graph->stem << ' ' << r.job.transport << ' ' << r.job.robots << " robots run "
    << r.job.run << ": ";
  if (std::isfinite(r.to_threshold[1]))
    s << "1e-2 at " << Fmt(r.to_threshold[1], "%.3g") << " s";
  else
    s << "1e-2 not reached (gradnorm " << (std::isfinite(r.final_gradnorm) ? Fmt(r.final_gradnorm, "%.2g") : "-") << ')';
  s << ", gap " << (std::isfinite(r.rel_gap) ? Fmt(r.rel_gap, "%.2g") : "-") << ", " << Fmt(r.rss_mb, "%.0f") << " MB, "
    << r.termination;
  if (r.exit_code != 0) s << " (exit " << r.exit_code << ": " << r.error.substr(0, 300) << ')';
  return s.str();
}

const char* kRunColumns =
    "graph,poses,edges,transport,robots,run,seed,time_limit_s,f_star,exit_code,termination,time_1e-1_s,time_1e-2_s,"
    "time_1e-3_s,rel_gap,final_gradnorm,total_updates,refine_tcg,messages_per_robot,bytes_per_robot,init_s,optimize_s,wall_s,"
    "peak_rss_mb,time_target_s\n";

std::string RunCsvRow(const ScaleOptions& o, const RunRecord& r) {
  const GraphInfo& g = *r.job.graph;
  std::ostringstream s;
  s << g.stem << ',' << g.poses << ',' << g.edges << ',' << r.job.transport << ',' << r.job.robots << ',' << r.job.run << ','
    << r.job.run << ',' << Fmt(o.time_limit, "%g") << ',' << (g.f_star ? Fmt(*g.f_star, "%.10g") : "") << ',' << r.exit_code
    << ',' << r.termination;
  for (double t : r.to_threshold) s << ',' << Cell(t);
  s << ',' << Cell(r.rel_gap) << ',' << Cell(r.final_gradnorm) << ',' << Cell(r.updates, "%.0f") << ','
    << Cell(r.refine_tcg, "%.0f") << ',' << Cell(r.messages, "%.0f") << ',' << Cell(r.bytes, "%.0f") << ',' << Cell(r.init_s) << ',' << Cell(r.optimize_s)
    << ',' << Cell(r.wall_s) << ',' << Cell(r.rss_mb, "%.1f") << ',' << Cell(r.to_target) << '\n';
  return s.str();
}

/// Medians over the runs of one graph x transport x team.
struct GroupSummary {
  const GraphInfo* graph = nullptr;
  std::string transport;
  int robots = 0, runs = 0;
  std::array<int, 3> reached{};
  std::array<double, 3> to_threshold{};  // median with not-reached as infinite: inf when most runs missed it
  double to_target = kInf;               // the same for RunRecord::to_target
  double rel_gap = kNaN, final_gradnorm = kNaN, updates = kNaN, messages = kNaN, bytes = kNaN, init_s = kNaN,
         wall_s = kNaN, rss_mb = kNaN;
  std::string terminations;  // e.g. "converged x3" or "converged x2, time_limit x1"
};

double MedianOf(const std::vector<RunRecord>& runs, double RunRecord::*field) {
  std::vector<double> v;
  for (const RunRecord& r : runs)
    if (std::isfinite(r.*field)) v.push_back(r.*field);
  return v.empty() ? kNaN : Median(v);
}

GroupSummary Summarise(const std::vector<RunRecord>& runs) {
  GroupSummary g;
  g.graph = runs.front().job.graph;
  g.transport = runs.front().job.transport;
  g.robots = runs.front().job.robots;
  g.runs = static_cast<int>(runs.size());
  for (std::size_t k = 0; k < kThresholds.size(); ++k) {
    std::vector<double> t;
    for (const RunRecord& r : runs) t.push_back(r.to_threshold[k]);
    g.reached[k] = static_cast<int>(std::count_if(t.begin(), t.end(), [](double x) { return std::isfinite(x); }));
    g.to_threshold[k] = Median(t);
  }
  std::vector<double> target;
  for (const RunRecord& r : runs) target.push_back(r.to_target);
  g.to_target = Median(target);
  g.rel_gap = MedianOf(runs, &RunRecord::rel_gap);
  g.final_gradnorm = MedianOf(runs, &RunRecord::final_gradnorm);
  g.updates = MedianOf(runs, &RunRecord::updates);
  g.messages = MedianOf(runs, &RunRecord::messages);
  g.bytes = MedianOf(runs, &RunRecord::bytes);
  g.init_s = MedianOf(runs, &RunRecord::init_s);
  g.wall_s = MedianOf(runs, &RunRecord::wall_s);
  g.rss_mb = MedianOf(runs, &RunRecord::rss_mb);
  std::map<std::string, int> count;
  for (const RunRecord& r : runs) ++count[r.termination];
  for (const auto& [name, n] : count) g.terminations += (g.terminations.empty() ? "" : ", ") + name + " x" + std::to_string(n);
  return g;
}

std::vector<GroupSummary> SummariseAll(const std::vector<RunRecord>& records) {
  std::vector<GroupSummary> out;
  for (std::size_t a = 0; a < records.size();) {
    std::size_t b = a;
    while (b < records.size() && records[b].job.graph == records[a].job.graph &&
           records[b].job.transport == records[a].job.transport && records[b].job.robots == records[a].job.robots)
      ++b;
    out.push_back(Summarise(std::vector<RunRecord>(records.begin() + static_cast<long>(a), records.begin() + static_cast<long>(b))));
    a = b;
  }
  return out;
}

std::string SummaryCsv(const std::vector<GroupSummary>& groups) {
  std::ostringstream s;
  s << "graph,poses,edges,transport,robots,runs,reached_1e-1,reached_1e-2,reached_1e-3,time_1e-1_s,time_1e-2_s,time_1e-3_s,"
       "rel_gap,final_gradnorm,total_updates,messages_per_robot,bytes_per_robot,init_s,wall_s,peak_rss_mb,terminations,"
       "time_target_s\n";
  for (const GroupSummary& g : groups) {
    s << g.graph->stem << ',' << g.graph->poses << ',' << g.graph->edges << ',' << g.transport << ',' << g.robots << ','
      << g.runs;
    for (int n : g.reached) s << ',' << n;
    for (double t : g.to_threshold) s << ',' << Cell(t);
    s << ',' << Cell(g.rel_gap) << ',' << Cell(g.final_gradnorm) << ',' << Cell(g.updates, "%.0f") << ','
      << Cell(g.messages, "%.0f") << ',' << Cell(g.bytes, "%.0f") << ',' << Cell(g.init_s) << ',' << Cell(g.wall_s) << ','
      << Cell(g.rss_mb, "%.1f") << ',' << g.terminations << ',' << Cell(g.to_target) << '\n';
  }
  return s.str();
}

std::string MdTime(double t) { return std::isfinite(t) ? Fmt(t, "%.3g") : "-"; }

std::string SummaryMarkdown(const ScaleOptions& o, const std::vector<GroupSummary>& groups) {
  std::ostringstream s;
  s << "| graph | poses | edges | transport | robots | runs | to 1e-1 s | to 1e-2 s | to 1e-3 s | to target s | rel gap | "
       "gradnorm | updates | msgs/robot | KB/robot | init s | wall s | RSS MB | termination |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const GroupSummary& g : groups) {
    s << "| " << g.graph->stem << " | " << g.graph->poses << " | " << g.graph->edges << " | " << g.transport << " | "
      << g.robots << " | " << g.runs;
    for (double t : g.to_threshold) s << " | " << MdTime(t);
    s << " | " << MdTime(g.to_target);
    s << " | " << (std::isfinite(g.rel_gap) ? Fmt(g.rel_gap, "%.2g") : "-") << " | " << Fmt(g.final_gradnorm, "%.2g")
      << " | " << Fmt(g.updates, "%.0f") << " | " << Fmt(g.messages, "%.0f") << " | " << Fmt(g.bytes / 1024.0, "%.0f")
      << " | " << Fmt(g.init_s, "%.2f") << " | " << Fmt(g.wall_s, "%.1f") << " | " << Fmt(g.rss_mb, "%.0f") << " | "
      << g.terminations << " |\n";
  }
  s << "\nMedians over " << o.runs << " run(s) (run k uses --seed k) of `asapp solve GRAPH --robots R --transport T "
    << "--time-limit " << Fmt(o.time_limit, "%g")
    << "` with the solve defaults otherwise (threads: rate 0, wall-clock time; sim: 1000 Hz, virtual time"
    << (o.sim_refine ? ", with --refine rtr: each exchange round 1 ms of virtual time" : "") << "), each a "
       "child process. 'to G s': seconds until the first trace.csv row with global gradnorm <= G, plus "
       "seconds.init, so initialisation counts (init runs in rounds before the clock starts and is wall-clock time on "
       "both executors; trace rows every 0.05 s, the solve default); '-' when most runs did not reach G. 'to target s': "
       "the same to the first row with gradnorm <= 1e-2 and lifted gap <= 1e-5 f* at once (needs f*). 'rel gap': summary.json's "
       "optimality_gap / f* = (cost of the rounded estimate - f*) / f*, '-' without f*; "
       "an f* read from a table is only as exact as its digits, so gaps below that precision may be negative. msgs/robot and KB/robot: "
       "median over robots of messages_sent and bytes_sent. RSS: the child's peak resident set (wait4 ru_maxrss). "
       "Machine: "
    << MachineDescription() << ".\n";
  return s.str();
}

/// Writes scale.csv, scale_summary.csv, scale.md and (unless --no-plots) scale.png.
void WriteReport(const ScaleOptions& o, const std::vector<RunRecord>& records) {
  std::string csv = kRunColumns;
  for (const RunRecord& r : records) csv += RunCsvRow(o, r);
  WriteBenchFile(o.common.out, "scale.csv", csv);
  const std::vector<GroupSummary> groups = SummariseAll(records);
  WriteBenchFile(o.common.out, "scale_summary.csv", SummaryCsv(groups));
  const std::string md = SummaryMarkdown(o, groups);
  WriteBenchFile(o.common.out, "scale.md", md);
  std::cout << md;
  if (o.common.no_plots) return;
  const std::string png = o.common.out + "/scale.png";
  const std::string err = RunPlotScript({"scale", o.common.out + "/scale_summary.csv", "--out", png, "--title",
                                         "asapp: time to gradnorm 1e-2 (median of " + std::to_string(o.runs) + ")"});
  BenchLog(err.empty() ? "plot: " + png : "plot skipped: " + err);
}

int RunScale(ScaleOptions& o) {
  if (o.common.out.empty()) o.common.out = "asapp-bench/scale";
  const std::string dir = ResolveDatasetsDir(o.datasets);
  for (int r : o.robots)
    if (r < 1) throw InvalidInput("expected --robots counts >= 1, found '" + std::to_string(r) + "'");
  if (o.no_sim) o.sim_robots.clear();
  for (int r : o.sim_robots)
    if (r < 1) throw InvalidInput("expected --sim-robots counts >= 1, found '" + std::to_string(r) + "'");
  const std::vector<GraphInfo> graphs = FindGraphs(o, dir);
  const std::vector<ScaleJob> plan = MakePlan(o, graphs);
  if (plan.empty()) throw InvalidInput("nothing to run: every graph x team combination was skipped");
  const std::string exe = SelfExecutable();
  std::string tmp = (fs::temp_directory_path() / "asapp-scale-XXXXXX").string();
  if (mkdtemp(tmp.data()) == nullptr) throw std::runtime_error("cannot create a temporary directory for the runs");
  BenchLog(std::to_string(plan.size()) + " runs of up to " + Fmt(o.time_limit, "%g") + " s each; outputs in " + o.common.out);
  std::vector<RunRecord> records;
  try {
    for (std::size_t k = 0; k < plan.size(); ++k) {
      records.push_back(RunOne(o, plan[k], exe, tmp));
      BenchLog(ProgressLine(k + 1, plan.size(), records.back()));
    }
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  fs::remove_all(tmp);
  WriteReport(o, records);
  return kExitSuccess;
}

}  // namespace

void RegisterBenchScaleCommand(CLI::App& bench, CommandBody& body) {
  auto o = std::make_shared<ScaleOptions>();
  CLI::App* cmd = bench.add_subcommand("scale", "Scaling with graph size and team size: time to gradnorm, traffic, memory");
  cmd->footer(
      "Every *.g2o graph in the folder x robots {3,5,8,16} on the threads executor (rate 0, wall-clock time),\n"
      "plus {32,64,128} robots on the sim executor (virtual time; skipped below 4 poses per robot), --runs runs\n"
      "each (run k: --seed k). Each run is a child `asapp solve` with the solve defaults; its peak RSS is measured.\n"
      "f* comes from the folder's README.md table (column 'f*'), or --f-star-file (NAME F lines); else gaps are empty.\n"
      "Writes DIR/{scale.csv (one row per run), scale_summary.csv (medians), scale.md, scale.png}.\n"
      "The full default set takes hours; restrict it for a first look.\n\n"
      "Examples:\n"
      "  asapp bench scale --datasets $ASAPP_DATASETS --out results/scale\n"
      "  asapp bench scale --datasets $ASAPP_DATASETS --graphs CSAIL,kitti_00 --robots 3,5 --sim-robots 32 --runs 1 --time-limit 10");
  cmd->add_option("--datasets", o->datasets, "Folder of *.g2o graphs (default $ASAPP_DATASETS)");
  cmd->add_option("--out", o->common.out, "Output directory (default asapp-bench/scale)");
  cmd->add_option("--graphs", o->graphs, "Only these graphs (file stems, e.g. CSAIL,kitti_00)")->delimiter(',');
  cmd->add_option("--robots", o->robots, "Team sizes on the threads executor")->delimiter(',')->capture_default_str();
  cmd->add_flag("--no-sim", o->no_sim, "Threads runs only (no sim team sizes)");
  cmd->add_flag("--sim-refine", o->sim_refine,
                "Sim runs refine in rounds first (--refine rtr; each exchange round costs one update period of "
                "virtual time): the model of the threads default at team sizes a machine cannot run as threads");
  cmd->add_option("--sim-robots", o->sim_robots, "Team sizes on the sim executor (virtual time)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--runs", o->runs, "Runs per graph x team (medians in scale_summary.csv)")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  cmd->add_option("--time-limit", o->time_limit, "Seconds per run (virtual for sim)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--f-star-file", o->f_star_file, "f* per graph: lines 'NAME F' or 'NAME,F', or a markdown table")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-plots", o->common.no_plots, "Write CSVs and Markdown only");
  cmd->callback([o, &body] { body = [o] { return RunScale(*o); }; });
}

}  // namespace asapp::cli
