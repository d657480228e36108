// The report of `asapp bench outliers`: scores of a rejection, the per-run CSV, medians over seeds,
// the Markdown table and the plot.
#include <cmath>
#include <iostream>
#include <map>
#include <sstream>

#include "asapp/common/statistics.h"
#include "bench_common.h"
#include "bench_outliers.h"

namespace asapp::cli {
namespace {

std::string Cell(double v, const char* format = "%.6g") { return std::isfinite(v) ? Fmt(v, format) : ""; }
std::string Md(double v, const char* format) { return std::isfinite(v) ? Fmt(v, format) : "-"; }

/// Medians over the seeds of one graph x fraction x method (over the runs where a value exists).
struct OutlierGroup {
  std::string graph, method;
  std::size_t poses = 0, closures = 0;
  double fraction = 0.0;
  int runs = 0, ok = 0;
  std::string statuses;  // e.g. "ok x2; timeout x1"
  double planted = kNoValue, rejected = kNoValue, precision = kNoValue, recall = kNoValue;
  double rotation_rmse_deg = kNoValue, translation_rmse_m = kNoValue, inlier_rel_gap = kNoValue;
  double wall_s = kNoValue, peak_rss_mb = kNoValue;
};

double MedianOf(const std::vector<const OutlierRunRow*>& rows, double OutlierRunRow::*field) {
  std::vector<double> v;
  for (const OutlierRunRow* r : rows)
    if (std::isfinite(r->*field)) v.push_back(r->*field);
  return v.empty() ? kNoValue : Median(v);
}

OutlierGroup Summarise(const std::vector<const OutlierRunRow*>& rows) {
  const OutlierRunRow& first = *rows.front();
  OutlierGroup g;
  g.graph = first.graph;
  g.method = first.method;
  g.poses = first.poses;
  g.closures = first.closures;
  g.fraction = first.fraction;
  g.runs = static_cast<int>(rows.size());
  std::map<std::string, int> count;
  std::vector<double> planted;
  for (const OutlierRunRow* r : rows) {
    ++count[r->status];
    g.ok += r->status == "ok" ? 1 : 0;
    planted.push_back(static_cast<double>(r->planted));
  }
  for (const auto& [name, n] : count) g.statuses += (g.statuses.empty() ? "" : "; ") + name + " x" + std::to_string(n);
  g.planted = Median(planted);
  g.rejected = MedianOf(rows, &OutlierRunRow::rejected);
  g.precision = MedianOf(rows, &OutlierRunRow::precision);
  g.recall = MedianOf(rows, &OutlierRunRow::recall);
  g.rotation_rmse_deg = MedianOf(rows, &OutlierRunRow::rotation_rmse_deg);
  g.translation_rmse_m = MedianOf(rows, &OutlierRunRow::translation_rmse_m);
  g.inlier_rel_gap = MedianOf(rows, &OutlierRunRow::inlier_rel_gap);
  g.wall_s = MedianOf(rows, &OutlierRunRow::wall_s);
  g.peak_rss_mb = MedianOf(rows, &OutlierRunRow::peak_rss_mb);
  return g;
}

/// Groups in first-seen order of graph x fraction x method.
std::vector<OutlierGroup> SummariseAll(const std::vector<OutlierRunRow>& rows) {
  std::vector<std::vector<const OutlierRunRow*>> groups;
  std::map<std::string, std::size_t> index;
  for (const OutlierRunRow& r : rows) {
    const std::string key = r.graph + '\n' + Fmt(r.fraction, "%.17g") + '\n' + r.method;
    const auto [it, added] = index.emplace(key, groups.size());
    if (added) groups.emplace_back();
    groups[it->second].push_back(&r);
  }
  std::vector<OutlierGroup> out;
  for (const auto& g : groups) out.push_back(Summarise(g));
  return out;
}

std::string SummaryCsv(const std::vector<OutlierGroup>& groups) {
  std::ostringstream s;
  s << "graph,poses,closures,fraction,method,runs,ok,statuses,planted,rejected,precision,recall,rotation_rmse_deg,"
       "translation_rmse_m,inlier_rel_gap,wall_s,peak_rss_mb\n";
  for (const OutlierGroup& g : groups)
    s << g.graph << ',' << g.poses << ',' << g.closures << ',' << Fmt(g.fraction, "%g") << ',' << g.method << ',' << g.runs
      << ',' << g.ok << ',' << g.statuses << ',' << Cell(g.planted) << ',' << Cell(g.rejected) << ',' << Cell(g.precision)
      << ',' << Cell(g.recall) << ',' << Cell(g.rotation_rmse_deg) << ',' << Cell(g.translation_rmse_m) << ','
      << Cell(g.inlier_rel_gap) << ',' << Cell(g.wall_s) << ',' << Cell(g.peak_rss_mb, "%.1f") << '\n';
  return s.str();
}

std::string SummaryMarkdown(const OutlierBenchOptions& o, const std::vector<OutlierGroup>& groups) {
  std::ostringstream s;
  s << "| graph | p | method | runs | status | planted | rejected | precision | recall | rot RMSE deg | trans RMSE | "
       "inlier gap | wall s | RSS MB |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const OutlierGroup& g : groups)
    s << "| " << g.graph << " | " << Fmt(g.fraction, "%g") << " | " << g.method << " | " << g.runs << " | " << g.statuses
      << " | " << Md(g.planted, "%.0f") << " | " << Md(g.rejected, "%.0f") << " | " << Md(g.precision, "%.3f") << " | "
      << Md(g.recall, "%.3f") << " | " << Md(g.rotation_rmse_deg, "%.3g") << " | " << Md(g.translation_rmse_m, "%.3g")
      << " | " << Md(g.inlier_rel_gap, "%.2g") << " | " << Md(g.wall_s, "%.1f") << " | " << Md(g.peak_rss_mb, "%.0f")
      << " |\n";
  s << "\nMedians over " << o.seeds << " seed(s) (over the runs that produced the value). p: share of the loop closures "
    << "replaced by random edges (PlantOutliers, seed k). Rejected: edges with final weight < 0.5 (none rejects nothing). "
       "precision = planted among rejected / rejected, recall = planted among rejected / planted ('-' when the "
       "denominator is 0). RMSEs (after rigid alignment) and the inlier gap (cost of the non-planted edges at the "
       "method's solution - f*) / f* are against the certified solution of the graph without its planted edges. "
       "Each run is a child asapp with --time-limit "
    << Fmt(o.time_limit, "%g") << ", killed at +" << Fmt(o.grace, "%g")
    << " s (timeout); time_limit: the run stopped itself at its limit (scored); unsupported: the child refused "
       "the method's flags. Machine: " << MachineDescription() << ".\n";
  return s.str();
}

}  // namespace

void ScoreRejection(const std::vector<bool>& rejected_mask, const std::vector<std::size_t>& planted, OutlierRunRow& row) {
  std::size_t rejected = 0, hits = 0;
  for (bool r : rejected_mask) rejected += r ? 1 : 0;
  for (std::size_t e : planted)
    if (e < rejected_mask.size() && rejected_mask[e]) ++hits;
  row.rejected = static_cast<double>(rejected);
  row.rejected_planted = static_cast<double>(hits);
  row.precision = rejected > 0 ? static_cast<double>(hits) / static_cast<double>(rejected) : kNoValue;
  row.recall = !planted.empty() ? static_cast<double>(hits) / static_cast<double>(planted.size()) : kNoValue;
}

std::string OutlierRunsCsv(const std::vector<OutlierRunRow>& rows) {
  std::ostringstream s;
  s << "graph,poses,edges,closures,robots,fraction,seed,method,status,exit_code,termination,gnc_termination,planted,"
       "rejected,rejected_planted,precision,recall,rotation_rmse_deg,translation_rmse_m,inlier_cost,reference_f_star,"
       "reference_certified,inlier_rel_gap,gnc_stages,total_updates,wall_s,peak_rss_mb,reference_s\n";
  for (const OutlierRunRow& r : rows)
    s << r.graph << ',' << r.poses << ',' << r.edges << ',' << r.closures << ',' << r.robots << ',' << Fmt(r.fraction, "%g")
      << ',' << r.seed << ',' << r.method << ',' << r.status << ',' << r.exit_code << ',' << r.termination << ','
      << r.gnc_termination << ',' << r.planted << ',' << Cell(r.rejected, "%.0f") << ',' << Cell(r.rejected_planted, "%.0f")
      << ',' << Cell(r.precision) << ',' << Cell(r.recall) << ',' << Cell(r.rotation_rmse_deg) << ','
      << Cell(r.translation_rmse_m) << ',' << Cell(r.inlier_cost, "%.10g") << ',' << Cell(r.reference_f_star, "%.10g") << ','
      << (r.reference_certified < 0 ? std::string() : std::to_string(r.reference_certified)) << ','
      << Cell(r.inlier_rel_gap) << ',' << Cell(r.gnc_stages, "%.0f") << ',' << Cell(r.total_updates, "%.0f") << ','
      << Cell(r.wall_s) << ',' << Cell(r.peak_rss_mb, "%.1f") << ',' << Cell(r.reference_s) << '\n';
  return s.str();
}

void WriteOutlierReport(const OutlierBenchOptions& o, const std::vector<OutlierRunRow>& rows) {
  WriteBenchFile(o.out, "outliers.csv", OutlierRunsCsv(rows));
  const std::vector<OutlierGroup> groups = SummariseAll(rows);
  const std::string summary = WriteBenchFile(o.out, "outliers_summary.csv", SummaryCsv(groups));
  const std::string md = SummaryMarkdown(o, groups);
  WriteBenchFile(o.out, "outliers.md", md);
  std::cout << md;
  if (o.no_plots) return;
  const std::string png = o.out + "/outliers.png";
  const std::string err = RunPlotScript({"outliers", summary, "--out", png, "--title",
                                         "asapp: planted outliers (median of " + std::to_string(o.seeds) + " seed(s))"});
  BenchLog(err.empty() ? "plot: " + png : "plot skipped: " + err);
}

}  // namespace asapp::cli
