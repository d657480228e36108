// Writing the outputs of `asapp solve` (docs/INTERFACES.md "Outputs of solve").
#ifndef ASAPP_APPS_SOLVE_OUTPUT_H_
#define ASAPP_APPS_SOLVE_OUTPUT_H_

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/graph/partition.h"

namespace asapp::cli {

/// summary.json of a solve. `reference` (global order) gives the RMSEs when not null.
nlohmann::json SolveSummaryJson(const PoseGraph& graph, const SolveOptions& options, const SolveResult& result,
                                const Poses* reference);

/// The `verification` object of summary.json and, with --verify, the certify-like top-level keys
/// certified, lambda_min, final_rank, suboptimality_bound, relative_suboptimality_bound.
void AddVerificationKeys(const SolveResult& result, nlohmann::json* summary);

/// Writes solution.g2o, robot_K.tum, trace.csv (and outliers.csv) and, last, `summary` as
/// summary.json into `dir`, as one set (output_set.h): `summary` gains `run_id` and `files`.
void WriteSolveOutputs(const std::string& dir, const PoseGraph& graph, const Partition& partition,
                       const SolveOptions& options, const SolveResult& result, nlohmann::json* summary);

/// TUM lines (`index tx ty tz qx qy qz qw`) of `poses` (indices into graph and estimate).
std::string TumLines(const PoseGraph& graph, const std::vector<std::size_t>& poses, const Poses& estimate);

/// trace.csv text: time_s,updates,lifted_cost,gradnorm,lifted_gap (gap empty without f*).
/// A robot's telemetry as summary.json records it (messages, bytes, staleness median/p99).
nlohmann::json RobotTelemetryJson(const RobotReport& t);

/// Prints a solve's summary: all of it as JSON with `json`, else the headline keys (unless --quiet).
void PrintSolveSummary(const nlohmann::json& summary, bool json);
/// A robust run's closing lines, each after a newline ("" otherwise): its counts, a warning when
/// the inliers leave the graph in pieces and, when the calibration rule fired without
/// --gnc-calibrate, the hint (CalibrationHint).
std::string RobustClosingLines(const SolveResult& result);
/// The team outputs WriteSolveOutputs wrote, as "{solution.g2o,...}" (outliers.csv in robust runs).
std::string SolveFilesWritten(const SolveResult& result);
/// One progress line of a solve (`tag`: "asapp", or "asapp mpi" from rank 0): time, updates,
/// cost and gradnorm, the gap when f* is known, the rounds or the converged robots, and in robust
/// runs the GNC counters and the weighted problem the rounds solve.
void PrintSolveProgress(const SolveProgress& p, const SolveOptions& s, int robots, const char* tag = "asapp");

std::string TraceCsv(const SolveResult& result, std::optional<double> f_star);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_SOLVE_OUTPUT_H_
