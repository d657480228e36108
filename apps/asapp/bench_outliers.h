// `asapp bench outliers` (bench_outliers.cc runs it, bench_outliers_report.cc reports it): how
// well each outlier-rejection method finds planted outliers and how close its trajectory stays to
// the certified solution of the graph without them (docs/INTERFACES.md "asapp bench outliers").
#ifndef ASAPP_APPS_BENCH_OUTLIERS_H_
#define ASAPP_APPS_BENCH_OUTLIERS_H_

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace asapp::cli {

/// The flags of `asapp bench outliers`.
struct OutlierBenchOptions {
  std::string datasets;  ///< --datasets DIR (default $ASAPP_DATASETS)
  std::string out;       ///< --out DIR (default asapp-bench/outliers)
  std::vector<std::string> graphs = {"CSAIL", "intel", "parking-garage", "sphere2500", "kitti_00", "city10000"};
  std::vector<double> fractions = {0.0, 0.1, 0.2, 0.3, 0.5};  ///< planted share of the loop closures
  int seeds = 3;                                              ///< seeds 1..N of PlantOutliers (and of solve)
  std::vector<std::string> methods = {"none", "certify-gnc", "async-gnc"};
  int robots = 5;                     ///< team of the solve methods (a graph with symbol keys uses its letters)
  double time_limit = 60.0;           ///< --time-limit of every run
  double grace = 30.0;                ///< a run still alive at time_limit + grace is killed
  double reference_time_limit = 600;  ///< limit of each in-process reference solve
  /// async-gnc-mpi: the MPI launcher, run as `MPIEXEC -n R asapp solve ... --transport mpi`
  /// (Open MPI's oversubscription and, as root, run-as-root are allowed through its environment
  /// variables unless already set).
  std::string mpiexec = "mpiexec";
  /// gtsam-gnc: the Python interpreter and the peer script (scripts/gtsam-gnc-peer.py), run as
  /// `PYTHON PEER G --out DIR`; a missing gtsam package makes the runs 'unsupported'.
  std::string python = "python3";
  std::string gtsam_peer = "scripts/gtsam-gnc-peer.py";
  bool keep_runs = false;             ///< keep planted graphs and run directories under DIR/work
  bool no_plots = false;
};

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// One row of DIR/outliers.csv: one method on one graph with planted outliers (fraction, seed).
/// NaN fields are written as empty cells (unknown or undefined).
struct OutlierRunRow {
  std::string graph;
  std::size_t poses = 0, edges = 0, closures = 0;
  int robots = 0;
  double fraction = 0.0;
  int seed = 0;
  std::string method;
  std::string status;           ///< ok, time_limit, timeout, failed, unsupported, plant_failed
  int exit_code = -1;           ///< the child's (-1: no child ran)
  std::string termination;      ///< summary.json "termination"
  std::string gnc_termination;  ///< summary.json "gnc_termination", when the method writes it
  std::size_t planted = 0;
  double rejected = kNoValue, rejected_planted = kNoValue, precision = kNoValue, recall = kNoValue;
  double rotation_rmse_deg = kNoValue, translation_rmse_m = kNoValue;
  double inlier_cost = kNoValue, reference_f_star = kNoValue, inlier_rel_gap = kNoValue;
  int reference_certified = -1;  ///< 1 or 0; -1: no reference
  double gnc_stages = kNoValue, total_updates = kNoValue, wall_s = kNoValue, peak_rss_mb = kNoValue;
  double reference_s = kNoValue;  ///< seconds of the reference solve (shared by the methods of a trial)
  std::string error;              ///< why a run failed (progress lines only, not in the CSV)
};

/// Precision and recall of a rejection (docs/INTERFACES.md): fills rejected, rejected_planted,
/// precision (empty when nothing was rejected) and recall (empty when nothing was planted).
/// `rejected_mask` has one entry per edge; `planted` holds edge indices.
void ScoreRejection(const std::vector<bool>& rejected_mask, const std::vector<std::size_t>& planted, OutlierRunRow& row);

/// DIR/outliers.csv: the header and one line per row.
std::string OutlierRunsCsv(const std::vector<OutlierRunRow>& rows);

/// Writes DIR/outliers.csv, outliers_summary.csv (medians over seeds per graph x fraction x
/// method) and outliers.md, prints the table to stdout and, unless --no-plots, draws outliers.png.
void WriteOutlierReport(const OutlierBenchOptions& options, const std::vector<OutlierRunRow>& rows);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_BENCH_OUTLIERS_H_
