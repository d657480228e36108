// `asapp certify GRAPH [--rank r0] [--max-rank r] [--out DIR] [--json] [--robust gnc-tls]`: the
// centralized certifiably correct solver (Riemannian staircase + optimality certificate), and its
// outlier-robust form by GNC-TLS (solver/gnc.h), docs/INTERFACES.md.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/logging.h"
#include "asapp/geometry/rounding.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/solver/gnc.h"
#include "certify_robust.h"
#include "robust_flags.h"
#include "cli_common.h"
#include "output_set.h"
#include "stop_signals.h"

namespace asapp::cli {
namespace {

struct CertifyCommandOptions {
  std::string graph;
  std::string initial;
  std::string out = "asapp-out";
  int rank = 5;
  int max_rank = 10;
  double eta_relative = CertificateOptions{}.eta_relative;
  double time_limit = 0.0;
  bool json = false;
  bool allow_unknown_tags = false;
  RobustFlags robust;
  bool gnc_calibrate = false;
};

// GNC options from the flags; InvalidInput for bad values and for GNC flags without gnc-tls.
GncOptions GncOptionsFromFlags(const CertifyCommandOptions& o) {
  CheckRobustFlags(o.robust, "certify");
  GncOptions g;
  if (o.robust.threshold_given) g.threshold_sq = o.robust.threshold_sq;
  g.mu_factor = o.robust.mu_factor;
  g.robust_odometry = o.robust.robust_odometry;
  if (o.gnc_calibrate && o.robust.robust != "gnc-tls")
    throw InvalidInput("certify: --gnc-calibrate needs --robust gnc-tls");
  if (o.gnc_calibrate && o.robust.threshold_given)
    throw InvalidInput("certify: --gnc-calibrate calibrates the default threshold; drop it or --gnc-threshold");
  g.calibrate_threshold = o.gnc_calibrate;
  std::string error;
  if (!g.IsValid(&error)) throw InvalidInput("certify: " + error);
  return g;
}

nlohmann::json SummaryJson(const CertifySummary& s, double parse_s, const std::string& graph_path) {
  nlohmann::json j;
  j["f_star"] = s.certified ? JsonNumber(s.f_star) : nlohmann::json(nullptr);
  j["certified"] = s.certified;
  j["lambda_min"] = JsonNumber(s.lambda_min);
  j["final_rank"] = s.final_rank;
  j["suboptimality_bound"] = s.certified ? JsonNumber(s.suboptimality_bound) : nlohmann::json(nullptr);
  j["seconds"] = JsonNumber(s.seconds + parse_s);
  nlohmann::json stages;
  stages["parse"] = JsonNumber(parse_s);
  for (const auto& [name, seconds] : s.stages) stages[name] = JsonNumber(seconds);
  j["stages"] = stages;
  j["termination"] = CertifyTerminationName(s.termination);
  j["cost"] = JsonNumber(s.f_star);
  j["lifted_cost"] = JsonNumber(s.lifted_cost);
  j["relative_suboptimality_bound"] =
      s.certified && s.f_star != 0.0 ? JsonNumber(s.suboptimality_bound / std::abs(s.f_star)) : nlohmann::json(nullptr);
  j["eta"] = JsonNumber(s.eta);
  j["eta_relative"] = JsonNumber(s.eta_relative);
  j["eta_scale"] = "max diagonal entry of Q";
  j["gradnorm"] = JsonNumber(s.gradient_norm);
  j["initial_rank"] = s.initial_rank;
  j["initialization"] = s.initialization;
  j["initial_cost"] = JsonNumber(s.initial_cost);
  j["rounding"] = RoundingName(RoundingMethod::kTopSubspace);
  j["preconditioner"] = s.preconditioner;
  j["graph"] = graph_path;
  j["poses"] = s.num_poses;
  j["edges"] = s.num_measurements;
  j["dim"] = s.dim;
  nlohmann::json steps = nlohmann::json::array();
  for (const StaircaseStep& step : s.staircase) {
    nlohmann::json t;
    t["rank"] = step.rank;
    t["rtr_termination"] = RtrTerminationName(step.rtr.termination);
    t["rtr_iterations"] = step.rtr.iterations;
    t["tcg_iterations"] = step.rtr.inner_iterations;
    t["lifted_cost"] = JsonNumber(step.rtr.final_cost);
    t["gradnorm"] = JsonNumber(step.rtr.final_gradient_norm);
    t["lambda_min"] = step.certificate.converged ? JsonNumber(step.certificate.lambda_min) : nlohmann::json(nullptr);
    t["certified"] = step.certificate.certified;
    t["escape_step"] = JsonNumber(step.escape_step);
    steps.push_back(t);
  }
  j["staircase"] = steps;
  if (!s.message.empty()) j["message"] = s.message;
  return j;
}

int RunCertify(const CertifyCommandOptions& o, const GlobalOptions& global) {
  using Clock = std::chrono::steady_clock;
  GncOptions gnc = GncOptionsFromFlags(o);  // bad flags fail before the graph is read
  const bool robust = o.robust.enabled();
  const Clock::time_point start = Clock::now();
  G2oReadOptions read;
  read.allow_unknown_tags = o.allow_unknown_tags;
  const PoseGraph graph = ReadG2o(o.graph, read);
  const double parse_s = std::chrono::duration<double>(Clock::now() - start).count();
  if (graph.num_measurements() == 0) throw InvalidInput(o.graph + ": the graph has no measurements to certify");
  Log(LogLevel::kSummary, "asapp certify: " + o.graph + ": " + std::to_string(graph.num_poses()) + " poses, " +
                              std::to_string(graph.num_measurements()) + " edges, " + std::to_string(graph.dim()) + "D");
  Poses initial;
  if (!o.initial.empty()) initial = ReadG2oEstimate(o.initial, graph);

  CertifyOptions options;
  options.initial_rank = o.rank;
  options.max_rank = o.max_rank;
  options.certificate.eta_relative = o.eta_relative;
  if (o.time_limit > 0.0) options.time_limit_s = o.time_limit;
  std::string error;
  if (!options.IsValid(graph.dim(), &error)) throw InvalidInput("certify: " + error);
  if (global.verbose) {
    std::ostringstream os;
    os << options;
    if (robust) os << gnc;
    Log(LogLevel::kPerIteration, "options:\n" + os.str());
  }
  // Progress: every RTR iteration with --verbose, else at most once a second after the first two.
  double last_print = 2.0;
  options.callback = [&](const CertifyProgress& p) {
    if (global.verbose || p.elapsed_s - last_print >= 1.0) {
      last_print = p.elapsed_s;
      std::ostringstream os;
      os << std::setprecision(10) << "[certify] rank " << p.rank << " iteration " << p.rtr.iteration << ": cost "
         << p.rtr.cost << ", gradnorm " << std::setprecision(3) << p.rtr.gradient_norm << ", tCG "
         << p.rtr.inner_iterations << ", " << std::setprecision(3) << p.elapsed_s << " s";
      Log(LogLevel::kSummary, os.str());
    }
    return !StopSignalScope::Requested();
  };

  if (robust) {
    gnc.stage_callback = [](const GncStage& st) {
      std::ostringstream os;
      os << std::setprecision(4) << "[gnc-tls] " << (st.pass > 1 ? "calibrated pass, " : "") << "stage " << st.stage
         << ": mu " << st.mu << ", weights sum "
         << st.weight_sum << ", rejected " << st.rejected << ", max r^2/cbar^2 " << st.max_ratio << ", "
         << (st.certified ? "certified" : "NOT certified") << ", " << st.seconds << " s";
      Log(LogLevel::kSummary, os.str());
    };
  }

  // Until the outputs are written, a stop signal only asks the solver to stop (a second one too).
  const StopSignalScope stop_signals;
  GncResult robust_result;
  CertifySummary plain;
  if (robust) {
    robust_result = SolveRobustCertified(graph, gnc, options, initial.empty() ? nullptr : &initial);
  } else {
    plain = SolveCertified(graph, options, initial.empty() ? nullptr : &initial);
  }
  const CertifySummary& s = robust ? robust_result.final_solve : plain;
  if (s.termination == CertifyTerminationReason::kInitializationFailed || (robust && robust_result.poses.empty())) {
    std::cerr << "asapp: certify failed: " << (robust ? robust_result.message : s.message) << std::endl;
    return kExitSolverFailed;
  }

  OutputSet outputs(o.out);
  {
    std::ostringstream g2o;
    g2o << outputs.CommentLine();
    WriteG2o(g2o, graph, robust ? robust_result.poses : s.poses);
    outputs.Add("solution.g2o", g2o.str());
  }
  nlohmann::json summary = SummaryJson(s, parse_s, o.graph);
  if (robust) {
    AddRobustKeys(graph, robust_result, parse_s, &summary);
    outputs.Add("outliers.csv", OutliersCsv(graph, robust_result));
  }
  outputs.Commit(&summary);

  if (o.json) {
    std::cout << summary.dump(2) << std::endl;
  } else if (global.quiet) {
    std::cout << s.BriefReport() << std::endl;
    if (robust) std::cout << GncReport(robust_result);
  } else {
    std::cout << s.FullReport();
    if (robust) std::cout << GncReport(robust_result);
    std::cout << "wrote " << o.out << "/solution.g2o" << (robust ? ", " + o.out + "/outliers.csv" : std::string())
              << " and " << o.out << "/summary.json" << std::endl;
  }
  if (robust && robust_result.calibration_advised && !robust_result.calibrated)
    std::cerr << "asapp: " << CalibrationHint(robust_result.calibrated_threshold_sq, robust_result.threshold_sq)
              << std::endl;
  if (!s.certified) {
    std::cerr << "asapp: warning: the result is NOT certified (" << CertifyTerminationName(s.termination) << ")"
              << (robust ? " (the final weighted problem)" : "") << std::endl;
  }
  if (robust && !robust_result.converged) {
    std::cerr << "asapp: warning: gnc-tls stopped before its weights were binary ("
              << GncTerminationName(robust_result.termination) << ")" << std::endl;
  }
  const bool stopped = robust ? robust_result.termination == GncTermination::kUserStopped
                              : s.termination == CertifyTerminationReason::kUserStopped;
  return stopped && StopSignalScope::Requested() ? kExitInterrupted : kExitSuccess;
}

}  // namespace

void RegisterCertifyCommand(CLI::App& app, const GlobalOptions& global, CommandBody& body) {
  auto opts = std::make_shared<CertifyCommandOptions>();
  CLI::App* cmd = app.add_subcommand("certify", "Solve a pose graph to a certified global optimum (centralized)");
  cmd->footer(
      "Riemannian staircase from rank r0 with a trust-region solver, then the certificate\n"
      "lambda_min(Q - Lambda) >= -eta, eta = eta-rel * max diag Q. Writes DIR/solution.g2o and\n"
      "DIR/summary.json (f_star, certified, lambda_min, final_rank, suboptimality_bound, seconds,\n"
      "stages). A result that is not certified exits 0 with certified: false and a warning.\n\n"
      "--robust gnc-tls: outlier rejection by graduated non-convexity for truncated least squares.\n"
      "Each stage runs the certifying solver on the problem weighted by the current edge weights;\n"
      "odometry keeps weight 1 unless --robust-odometry. Also writes DIR/outliers.csv\n"
      "(i,j,weight,residual_sq,inlier), and summary.json gains robust, edges_rejected, gnc_stages,\n"
      "gnc_threshold_sq. There, certified means only: the weighted problem at the final weights is\n"
      "certified (TLS itself is not). Default threshold: the family-wise chi-square rule of\n"
      "docs/DESIGN.md \"Outlier rejection (GNC-TLS)\". --gnc-calibrate: when the accepted residuals\n"
      "lie far inside it (10 x their 99th percentile below half of it: conservative information\n"
      "matrices), GNC runs once more at that threshold (summary.json: gnc_calibrated); it helps where\n"
      "outliers fit under the default (intel), and can drop a true closure that strains odometry.\n\n"
      "Example:\n"
      "  asapp certify $ASAPP_DATASETS/CSAIL.g2o --out out/csail\n"
      "  asapp certify data/tiny_3d.g2o --rank 3 --max-rank 6 --json\n"
      "  asapp certify corrupted.g2o --robust gnc-tls --out out/robust");
  cmd->add_option("GRAPH", opts->graph, "Pose graph (g2o, 2D or 3D)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--rank", opts->rank, "Initial relaxation rank r0 (>= d)")->capture_default_str();
  cmd->add_option("--max-rank", opts->max_rank, "Highest rank of the staircase")->capture_default_str();
  cmd->add_option("--out", opts->out, "Output directory (created; files replaced atomically)")->capture_default_str();
  cmd->add_option("--initial", opts->initial, "Start from this estimate (g2o VERTEX lines) instead of chordal")
      ->check(CLI::ExistingFile);
  cmd->add_option("--eta-rel", opts->eta_relative, "Certificate tolerance relative to max diag Q")
      ->capture_default_str();
  cmd->add_option("--time-limit", opts->time_limit, "Stop after this many seconds (0: no limit)");
  cmd->add_flag("--json", opts->json, "Print summary.json to stdout instead of the report");
  cmd->add_flag("--allow-unknown-tags", opts->allow_unknown_tags, "Skip unknown g2o tags with a warning");
  RegisterRobustFlags(cmd, &opts->robust);
  cmd->add_flag("--gnc-calibrate", opts->gnc_calibrate,
                "gnc-tls: run again at a threshold calibrated to the accepted residuals (off by default)");
  cmd->callback([opts, &global, &body] { body = [opts, &global] { return RunCertify(*opts, global); }; });
}

}  // namespace asapp::cli
