// `asapp eval GRAPH ESTIMATE [--reference REF] [--json]`: metrics of an SE(d) estimate.
#include <memory>

#include "asapp/common/logging.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/problem/evaluation.h"
#include "cli_common.h"

namespace asapp::cli {
namespace {

struct EvalOptions {
  std::string graph;
  std::string estimate;
  std::string reference;
  bool json = false;
  bool allow_unknown_tags = false;
};

int RunEval(const EvalOptions& o) {
  G2oReadOptions read;
  read.allow_unknown_tags = o.allow_unknown_tags;
  const PoseGraph graph = ReadG2o(o.graph, read);
  Log(LogLevel::kPerIteration, "read " + o.graph + ": " + std::to_string(graph.num_poses()) + " poses, " +
                                   std::to_string(graph.num_measurements()) + " edges, " +
                                   std::to_string(graph.dim()) + "D");
  const Poses estimate = ReadG2oEstimate(o.estimate, graph);
  Poses reference;
  if (!o.reference.empty()) reference = ReadG2oEstimate(o.reference, graph);
  const EstimateEvaluation e = EvaluateEstimate(graph, estimate, o.reference.empty() ? nullptr : &reference);
  nlohmann::json out;
  out["cost"] = JsonNumber(e.cost);
  out["gradnorm"] = JsonNumber(e.gradnorm);
  out["rotation_rmse_deg"] = e.errors ? JsonNumber(e.errors->rotation_rmse_deg) : nlohmann::json(nullptr);
  out["translation_rmse_m"] = e.errors ? JsonNumber(e.errors->translation_rmse_m) : nlohmann::json(nullptr);
  out["poses"] = graph.num_poses();
  out["edges"] = graph.num_measurements();
  PrintResult(out, o.json);
  return kExitSuccess;
}

}  // namespace

void RegisterEvalCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandBody& body) {
  auto opts = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", "Evaluate an SE(d) estimate of a pose graph");
  cmd->footer(
      "Prints cost (MLE, no factor 1/2), gradnorm (Riemannian gradient on SE(d)), and with\n"
      "--reference the rotation (deg) and translation (m) RMSE after the best rigid alignment.\n\n"
      "Example:\n"
      "  asapp eval data/tiny_3d.g2o data/tiny_3d.g2o --json\n"
      "  asapp eval $ASAPP_DATASETS/CSAIL.g2o out/solution.g2o --reference certified.g2o");
  cmd->add_option("GRAPH", opts->graph, "Pose graph (g2o, 2D or 3D)")->required()->check(CLI::ExistingFile);
  cmd->add_option("ESTIMATE", opts->estimate, "Estimate: a g2o file whose VERTEX lines give every pose")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--reference", opts->reference, "Reference estimate (g2o VERTEX lines) for RMSEs")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", opts->json, "Print one JSON object instead of key: value lines");
  cmd->add_flag("--allow-unknown-tags", opts->allow_unknown_tags, "Skip unknown g2o tags with a warning");
  cmd->callback([opts, &body] { body = [opts] { return RunEval(*opts); }; });
}

}  // namespace asapp::cli
