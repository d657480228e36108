// `asapp simulate [--robots 5] [--poses-per-robot 100] [--seed 1] --out DIR`: the paper's
// simulated multi-robot scenario (Fig. 2) as DIR/graph.g2o and DIR/ground_truth.g2o.
#include <memory>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/common/file_util.h"
#include "asapp/common/logging.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/simulation.h"
#include "cli_common.h"

namespace asapp::cli {
namespace {

struct SimulateCommandOptions {
  SimulationOptions simulation;  // the scenario
  std::string out;               // output directory
  bool json = false;             // summary as JSON
};

int RunSimulate(const SimulateCommandOptions& o) {
  std::string error;
  if (!o.simulation.IsValid(&error)) throw InvalidInput("simulate: " + error);
  std::ostringstream config;
  config << o.simulation;
  Log(LogLevel::kPerIteration, "simulation options:\n" + config.str());

  const SimulatedScenario s = SimulateScenario(o.simulation);
  CreateDirectories(o.out);
  const std::string graph_path = o.out + "/graph.g2o", truth_path = o.out + "/ground_truth.g2o";
  WriteG2o(graph_path, s.graph);  // no initial estimate: EDGE lines only
  std::ostringstream truth;
  WriteG2oPoses(truth, s.graph, s.ground_truth);
  WriteFileAtomically(truth_path, truth.str());

  nlohmann::json out;
  out["robots"] = o.simulation.robots;
  out["poses"] = s.graph.num_poses();
  out["edges"] = s.graph.num_measurements();
  out["odometry_edges"] = s.odometry_edges;
  out["intra_robot_loop_closures"] = s.intra_robot_loop_closures;
  out["inter_robot_loop_closures"] = s.inter_robot_loop_closures;
  out["forced_loop_closures"] = s.forced_loop_closures;
  out["graph"] = graph_path;
  out["ground_truth"] = truth_path;
  PrintResult(out, o.json);
  return kExitSuccess;
}

}  // namespace

void RegisterSimulateCommand(CLI::App& app, const GlobalOptions& /*global*/, CommandBody& body) {
  auto opts = std::make_shared<SimulateCommandOptions>();
  SimulationOptions& s = opts->simulation;
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate the paper's multi-robot lawn-mower scenario (Fig. 2)");
  cmd->footer(
      "Robots drive lawn-mower paths side by side on a 3D grid (1 m cells); odometry along each path,\n"
      "loop closures between non-consecutive poses within the radius (inside and across robots).\n"
      "Rotation noise: isotropic Langevin, kappa = 1/(2 sigma_R^2); translation noise: N(0, sigma_t^2 I).\n"
      "Writes DIR/graph.g2o (EDGE lines, GTSAM symbol keys 'a', 'b', ... per robot) and\n"
      "DIR/ground_truth.g2o (VERTEX lines of the true poses, same keys).\n\n"
      "Example:\n"
      "  asapp simulate --out data/sim5\n"
      "  asapp simulate --robots 3 --poses-per-robot 20 --seed 7 --out /tmp/sim3");
  cmd->add_option("--robots", s.robots, "Number of robots (1..26)")->capture_default_str();
  cmd->add_option("--poses-per-robot", s.poses_per_robot, "Poses per robot trajectory")->capture_default_str();
  cmd->add_option("--seed", s.seed, "Seed of all randomness (same seed, same files)")->capture_default_str();
  cmd->add_option("--loop-closure-probability", s.loop_closure_probability,
                  "Probability of keeping each candidate loop closure")
      ->capture_default_str();
  cmd->add_option("--rotation-noise-deg", s.rotation_noise_deg, "sigma_R: per-axis rotation noise std (deg)")
      ->capture_default_str();
  cmd->add_option("--translation-noise-m", s.translation_noise_m, "sigma_t: per-axis translation noise std (m)")
      ->capture_default_str();
  cmd->add_option("--out", opts->out, "Output directory (created; files replaced atomically)")->required();
  cmd->add_flag("--json", opts->json, "Print the summary as one JSON object");
  cmd->callback([opts, &body] { body = [opts] { return RunSimulate(*opts); }; });
}

}  // namespace asapp::cli
