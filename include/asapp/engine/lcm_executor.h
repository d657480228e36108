/// \file
/// The `lcm` executor: this process runs one robot of a team whose other robots run in other
/// processes, on this host or others, over LCM (transport/lcm_transport.h). No central process and
/// no synchronisation. It runs the process executors' lifecycle with LCM messages as collectives
/// (docs/ARCHITECTURE.md "The team lifecycle of the process executors"):
///
///   start-up   every robot publishes a hello now and then (who it is, whom it needs); robot 0
///              publishes the team record (the lift, its anchor pose) every team_period; the others
///              wait for the lift, bounded by --time-limit, then build their agent
///   run        the robot driver in process mode on vertex-id poses (--robot-graph files may
///              index differently)
///   end        robot 0 publishes its final anchor for final_linger seconds; every robot rounds
///              its own poses with robot 0's anchor (the final one when it arrives within
///              anchor_wait, else the latest); with --gather every robot re-sends its final lifted
///              poses and record until robot 0 acknowledges them (bounded by gather_timeout), and
///              robot 0 evaluates and rounds the whole team's estimate
///
/// Evaluation (--trace-snapshots, which shares lifted snapshots, i.e. private poses, for
/// measurement only): every robot publishes its lifted poses at the instants of a grid of
/// --trace-period on the system clock and robot 0 evaluates the global metrics at each instant
/// every robot's snapshot arrived for.
#ifndef ASAPP_ENGINE_LCM_EXECUTOR_H_
#define ASAPP_ENGINE_LCM_EXECUTOR_H_

#include <atomic>
#include <string>
#include <vector>

#include "asapp/engine/solve_options.h"
#include "asapp/engine/solve_result.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/transport/lcm_transport.h"

namespace asapp {

/// What the lcm executor adds to SolveOptions.
struct LcmRunOptions {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";  ///< --lcm-url
  std::string team = "asapp";        ///< --team: channel prefix
  double drop_rate = 0.0;            ///< --drop-rate: injected loss of received messages
  double min_publish_interval = 0.0005;  ///< --lcm-min-interval: separator sets at most this often (s)
  bool gather = false;               ///< --gather: robot 0 collects the team's final poses
  bool trace_snapshots = false;      ///< --trace-snapshots: global trace from shared snapshots (evaluation)
  double hello_period = 0.5;         ///< Seconds between hellos.
  double team_period = 0.1;          ///< Robot 0: seconds between team records.
  double anchor_wait = 5.0;          ///< Seconds a robot waits for robot 0's final anchor.
  double gather_timeout = 10.0;      ///< Seconds robot 0 waits for the others' final poses.
  double final_linger = 1.0;         ///< Robot 0: seconds of final team records after it finished.
  std::size_t max_message_bytes = 60000;  ///< Split larger separator sets (see LcmTransportOptions).
  std::vector<std::uint8_t> team_key;  ///< --team-key: authenticate every message (empty: none).

  bool IsValid(std::string* error) const;
};

/// What one process produced.
struct LcmRobotOutcome {
  int robot = -1;
  SolveResult result;               ///< This robot's run: termination, step, seconds, robots = {its own}.
                                    ///< With a complete --gather on robot 0: the whole team's result.
  std::vector<std::size_t> own_poses;  ///< This robot's poses (indices of the graph given).
  Poses own_estimate;               ///< Its poses rounded with robot 0's anchor, own_poses order.
  bool anchor_final = false;        ///< Rounded with robot 0's final anchor (else its latest).
  bool gathered = false;            ///< Robot 0 with --gather: every robot's poses arrived.
  std::vector<int> missing;         ///< Robot 0 with --gather: robots whose poses did not arrive.
  LcmTransportCounters counters;    ///< The transport's counters.
  std::vector<LcmHello> peers;      ///< Newest hello of each peer heard.
};

/// Runs robot options.robot (0..options.robots-1). `graph` is the whole graph, or with
/// options.robot_graph set, this robot's per-robot graph. `warm_start` (this graph's order) may be
/// null. Never throws for network or numerical trouble: result.termination says what happened.
/// Throws InvalidInput for bad options.
LcmRobotOutcome RunLcmRobot(const PoseGraph& graph, const SolveOptions& options, const LcmRunOptions& lcm_options,
                            const Poses* warm_start, const std::atomic<bool>* interrupt);

}  // namespace asapp

#endif  // ASAPP_ENGINE_LCM_EXECUTOR_H_
