#include "solve_output.h"

#include "solve_robust.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "asapp/geometry/alignment.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/symbol_key.h"
#include "asapp/common/logging.h"
#include "cli_common.h"
#include "output_set.h"

namespace asapp::cli {
namespace {

std::string Number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

nlohmann::json Gap(double value, std::optional<double> f_star) {
  return f_star ? JsonNumber(value - *f_star) : nlohmann::json(nullptr);
}

}  // namespace

std::string TumLines(const PoseGraph& graph, const std::vector<std::size_t>& poses, const Poses& estimate) {
  std::ostringstream out;
  for (std::size_t k : poses) {
    const Pose& p = estimate[k];
    const std::uint64_t id = graph.id(k);
    const std::uint64_t index = IsSymbolKey(id) ? SymbolIndex(id) : id;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    R.topLeftCorner(p.dim(), p.dim()) = p.R;
    t.head(p.dim()) = p.t;
    const Eigen::Quaterniond q = QuaternionFromRotation(R);
    out << index << ' ' << Number(t.x()) << ' ' << Number(t.y()) << ' ' << Number(t.z()) << ' ' << Number(q.x())
        << ' ' << Number(q.y()) << ' ' << Number(q.z()) << ' ' << Number(q.w()) << '\n';
  }
  return out.str();
}

std::string TraceCsv(const SolveResult& result, std::optional<double> f_star) {
  std::ostringstream out;
  out << "time_s,updates,lifted_cost,gradnorm,lifted_gap\n";
  for (const TraceSample& s : result.trace) {
    out << Number(s.time_s) << ',' << s.updates << ',' << Number(s.lifted_cost) << ',' << Number(s.gradnorm) << ',';
    if (f_star) out << Number(s.lifted_cost - *f_star);
    out << '\n';
  }
  return out.str();
}

nlohmann::json SolveSummaryJson(const PoseGraph& graph, const SolveOptions& options, const SolveResult& r,
                                const Poses* reference) {
  nlohmann::json j;
  j["cost"] = JsonNumber(r.cost);
  j["lifted_cost"] = JsonNumber(r.lifted_cost);
  j["gradnorm"] = JsonNumber(r.gradnorm);
  j["optimality_gap"] = Gap(r.cost, options.f_star);
  j["lifted_gap"] = Gap(r.lifted_cost, options.f_star);
  j["f_star"] = options.f_star ? JsonNumber(*options.f_star) : nlohmann::json(nullptr);
  if (reference != nullptr && !r.poses.empty()) {
    const TrajectoryErrors e = ComputeTrajectoryErrors(r.poses, *reference);
    j["rotation_rmse_deg"] = JsonNumber(e.rotation_rmse_deg);
    j["translation_rmse_m"] = JsonNumber(e.translation_rmse_m);
  } else {
    j["rotation_rmse_deg"] = nullptr;
    j["translation_rmse_m"] = nullptr;
  }
  j["initial_lifted_cost"] = JsonNumber(r.initial_lifted_cost);
  j["initial_lifted_gap"] = Gap(r.initial_lifted_cost, options.f_star);
  j["initial_gradnorm"] = JsonNumber(r.initial_gradnorm);
  j["rounding"] = RoundingName(r.rounding);
  {
    nlohmann::json candidates = nlohmann::json::object();
    for (const auto& [method, cost] : r.rounding_candidates) candidates[RoundingName(method)] = JsonNumber(cost);
    j["rounding_candidates"] = candidates;
  }
  j["step"] = JsonNumber(r.step);
  j["step_rule"] = StepRuleName(r.step_rule);
  j["step_inputs"] = {{"L", r.step_inputs.L}, {"alpha", r.step_inputs.alpha}, {"rho", r.step_inputs.rho},
                      {"B", r.step_inputs.B}, {"rate_hz", r.step_inputs.rate_hz}, {"window_s", r.step_inputs.window_s},
                      {"preconditioned", r.step_inputs.preconditioned}};
  j["rate_hz"] = JsonNumber(r.rate_hz);
  j["termination"] = TerminationName(r.termination);
  if (!r.message.empty()) j["message"] = r.message;
  j["executor"] = r.executor;
  j["init"] = r.init;
  j["local_solver"] = LocalSolverName(options.local_solver);
  j["init_rounds"] = r.init_rounds;
  j["refine"] = {{"method", r.refine.method.empty() ? "none" : r.refine.method},
                 {"termination", r.refine.termination.empty() ? "-" : r.refine.termination},
                 {"iterations", r.refine.iterations},
                 {"tcg_iterations", r.refine.tcg_iterations},
                 {"tangent_from_iteration", r.refine.tangent_from_iteration},
                 {"coarse_levels", r.refine.coarse_levels},
                 {"gnc_passes", r.refine.gnc_passes},
                 {"gnc_reweighs", r.refine.gnc_reweighs},
                 {"exchanges", r.refine.exchanges},
                 {"seconds", r.refine.seconds},
                 {"lifted_cost", JsonNumber(r.refine.method.empty() ? NAN : r.refine.lifted_cost)},
                 {"gradnorm", JsonNumber(r.refine.method.empty() ? NAN : r.refine.gradnorm)}};
  j["init_messages"] = r.init_messages;
  j["total_updates"] = r.total_updates;
  j["seconds"] = {{"init", r.seconds_init}, {"factorize", r.seconds_factorize}, {"optimize", r.seconds_optimize},
                  {"optimize_wall", r.wall_seconds_optimize}};
  j["poses"] = graph.num_poses();
  j["edges"] = graph.num_measurements();
  j["options"] = {{"robots", options.robots}, {"rank", options.rank}, {"rate_hz", options.Rate()},
                  {"comm_period", options.comm_period}, {"latency", options.latency}, {"time_limit", options.time_limit},
                  {"grad_tol", options.grad_tol}, {"local_grad_tol", options.LocalGradTol()}, {"precondition", options.precondition}, {"seed", options.seed}};
  nlohmann::json robots = nlohmann::json::array();
  for (std::size_t a = 0; a < r.robots.size(); ++a) {
    const RobotReport& t = r.robots[a];
    nlohmann::json robot = {{"robot", a}, {"updates", t.updates}};
    robot.update(RobotTelemetryJson(t));
    robot["local_gradnorm"] = JsonNumber(t.final_local_gradnorm);
    robots.push_back(robot);
  }
  j["robots"] = robots;
  AddSolveRobustKeys(r.robust, &j);
  AddVerificationKeys(r, &j);
  return j;
}

void AddVerificationKeys(const SolveResult& r, nlohmann::json* j) {
  const VerificationReport& v = r.verification;
  nlohmann::json steps = nlohmann::json::array();
  for (const VerificationStep& s : v.steps)
    steps.push_back({{"rank", s.rank},
                     {"converged", s.converged},
                     {"certified", s.certified},
                     {"lambda_min", JsonNumber(s.lambda_min)},
                     {"residual", JsonNumber(s.residual)},
                     {"iterations", s.iterations},
                     {"exchanges", s.exchanges},
                     {"messages", s.messages},
                     {"bytes", s.bytes},
                     {"reductions", s.reductions},
                     {"seconds", JsonNumber(s.seconds)},
                     {"escape_step", JsonNumber(s.escape_step)},
                     {"escape_cost", JsonNumber(s.escape_cost)}});
  const bool ran = v.enabled && !v.steps.empty();
  (*j)["verification"] = {{"enabled", v.enabled},
                          {"method", v.enabled ? "team-lobpcg" : "none"},
                          {"termination", v.termination.empty() ? "-" : v.termination},
                          {"certified", v.certified},
                          {"lambda_min", ran ? JsonNumber(v.lambda_min) : nlohmann::json(nullptr)},
                          {"eta", ran ? JsonNumber(v.eta) : nlohmann::json(nullptr)},
                          {"eta_relative", JsonNumber(v.eta_relative)},
                          {"eta_scale", "max diagonal entry of Q"},
                          {"problem", v.weighted ? "weighted (the final robust weights)" : "plain"},
                          {"initial_rank", v.initial_rank},
                          {"final_rank", v.final_rank},
                          {"seconds", JsonNumber(v.seconds)},
                          {"exchanges", v.exchanges},
                          {"messages", v.messages},
                          {"bytes", v.bytes},
                          {"reductions", v.reductions},
                          {"steps", steps}};
  if (!v.enabled) return;
  // As `asapp certify`'s keys: a certified team's lifted cost is a lower bound on f*.
  (*j)["certified"] = v.certified;
  (*j)["lambda_min"] = ran ? JsonNumber(v.lambda_min) : nlohmann::json(nullptr);
  (*j)["final_rank"] = v.final_rank;
  const double bound = std::max(0.0, r.cost - r.lifted_cost);
  (*j)["suboptimality_bound"] = v.certified ? JsonNumber(bound) : nlohmann::json(nullptr);
  (*j)["relative_suboptimality_bound"] =
      v.certified && r.cost != 0.0 ? JsonNumber(bound / std::abs(r.cost)) : nlohmann::json(nullptr);
}

void WriteSolveOutputs(const std::string& dir, const PoseGraph& graph, const Partition& partition,
                       const SolveOptions& options, const SolveResult& result, nlohmann::json* summary) {
  OutputSet set(dir);
  if (!result.poses.empty()) {
    std::ostringstream g2o;
    g2o << set.CommentLine();
    WriteG2o(g2o, graph, result.poses);
    set.Add("solution.g2o", g2o.str());
    for (int a = 0; a < partition.num_robots; ++a)
      set.Add("robot_" + std::to_string(a) + ".tum",
              TumLines(graph, partition.poses_of_robot[static_cast<std::size_t>(a)], result.poses));
  }
  if (result.robust.method != "none" && !result.robust.weights.empty())
    set.Add("outliers.csv", SolveOutliersCsv(graph, result.robust));
  set.Add("trace.csv", TraceCsv(result, options.f_star));
  set.Commit(summary);
}

nlohmann::json RobotTelemetryJson(const RobotReport& t) {
  return {{"messages_sent", t.messages_sent},
          {"messages_received", t.messages_received},
          {"messages_rejected", t.messages_rejected},
          {"bytes_sent", t.bytes_sent},
          {"bytes_received", t.bytes_received},
          {"init_messages_sent", t.init_messages_sent},
          {"staleness_updates", {{"median", t.staleness_updates_median}, {"p99", t.staleness_updates_p99}}},
          {"staleness_s", {{"median", t.staleness_s_median}, {"p99", t.staleness_s_p99}}}};
}

void PrintSolveSummary(const nlohmann::json& summary, bool json) {
  if (json) {
    std::cout << summary.dump(2) << std::endl;
    return;
  }
  if (GetLogLevel() == LogLevel::kSilent) return;
  nlohmann::json brief;
  for (const char* key : {"termination", "cost", "lifted_cost", "gradnorm", "optimality_gap", "lifted_gap",
                          "initial_lifted_gap", "rotation_rmse_deg", "translation_rmse_m", "step", "rate_hz", "total_updates",
                          "certified", "lambda_min", "final_rank", "suboptimality_bound"})
    if (summary.contains(key)) brief[key] = summary[key];
  if (summary.contains("seconds")) brief["seconds_optimize"] = summary["seconds"]["optimize"];
  PrintResult(brief, false);
}

void PrintSolveProgress(const SolveProgress& p, const SolveOptions& s, int robots, const char* tag) {
  std::ostringstream line;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "[%s] t=%7.2f s  updates=%9llu  lifted_cost=%.6g  gradnorm=%.3e", tag, p.time_s,
                static_cast<unsigned long long>(p.updates), p.lifted_cost, p.gradnorm);
  line << buf;
  if (s.f_star) {
    std::snprintf(buf, sizeof(buf), "  lifted_gap=%.3e", p.lifted_cost - *s.f_star);
    line << buf;
  }
  if (p.refine_iteration > 0)
    line << "  refining in rounds: step " << p.refine_iteration << ", " << p.refine_tcg << " tCG";
  else
    line << "  converged robots " << p.robots_done << "/" << robots;
  if (p.gnc_stage >= 0)
    line << "  gnc stage " << p.gnc_stage << ", rejected " << p.gnc_rejected << ", settled " << p.gnc_settled << "/" << robots;
  if (p.weighted_cost >= 0.0) {
    std::snprintf(buf, sizeof(buf), "  weighted: cost %.6g, gradnorm %.3e", p.weighted_cost, p.weighted_gradnorm);
    line << buf;
  }
  Log(LogLevel::kSummary, line.str());
}

std::string RobustClosingLines(const SolveResult& result) {
  const RobustReport& r = result.robust;
  if (r.method == "none") return "";
  std::ostringstream out;
  out << "\nrobust: " << r.method << ", " << r.edges_rejected << " of " << r.weights.size() << " edges rejected, "
      << r.stages << " stages, " << (r.settled ? "every robot's weights final" : "weights NOT final on every robot")
      << ", " << r.refactorizations << " refactorizations (" << r.refactorize_seconds
      << " s); cost and gradnorm are the weighted problem's";
  if (r.kept_components > 1)
    out << "\nrobust: warning: the kept edges leave the graph in " << r.kept_components
        << " pieces: the rejected edges were their only links, so the map does not fix how the pieces sit "
           "relative to each other (check those closures, or add trusted ones between the pieces)";
  if (r.calibration_advised && !r.calibrated) out << "\n" << CalibrationHint(r.calibrated_threshold_sq, r.threshold_sq);
  return out.str();
}

std::string SolveFilesWritten(const SolveResult& result) {
  return std::string("{solution.g2o,robot_K.tum,trace.csv,summary.json") +
         (result.robust.method != "none" ? ",outliers.csv" : "") + "}";
}

}  // namespace asapp::cli
