// RunAgentLoop in process mode, the path of the mpi and lcm executors: every robot in its own
// thread with only its per-robot graph (ExtractRobotGraph -> MakeViewFromRobotGraph), poses named
// by vertex id on the wire (IdTranslatingTransport over an InProcessNetwork), initialised
// asynchronously (no rounds), stopping by itself. The team reaches the certified optimum, also
// when one robot joins late; a straggler does not hold the others back.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include "asapp/engine/agent_loop.h"
#include "engine/agent_setup.h"
#include "asapp/geometry/lifted.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/robot_graph.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/transport/id_translation.h"
#include "asapp/transport/in_process_network.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

constexpr double kTimeLimitS = 8.0;     // per robot, wall clock; convergence takes well under 2 s
constexpr double kGradTol = 1e-4;
constexpr double kGapTol = 1e-5;        // relative to f*
constexpr double kLateJoinS = 0.5;

struct Robot {
  PoseGraph graph;                      // its per-robot graph
  RobotView view;
  std::unique_ptr<Agent> agent;
  std::unique_ptr<Transport> endpoint;
  std::unique_ptr<IdTranslatingTransport> wire;
  AgentLoopResult loop;
};

struct TeamRun {
  std::vector<Robot> robots;
  Matrix X;  // gathered, full-graph order
};

/// Runs the team of `graph` with robot `late` (or -1) starting `late_s` later.
TeamRun RunTeam(const PoseGraph& graph, SolveOptions options, int late, double late_s, bool idle = true) {
  const Partition partition = PartitionGraph(graph, 0);
  const int n = partition.num_robots;
  options.robots = n;
  std::vector<RobotView> full_views;
  for (int a = 0; a < n; ++a) full_views.push_back(MakeRobotView(graph, partition, a));
  SolveResult step;
  ChooseStep(options, ComputeTeamStepFacts(full_views), /*concurrent=*/true, 0.0, &step);
  const Matrix lift = DrawTeamLift(options, options.rank, graph.dim());

  TeamRun run;
  run.robots.resize(static_cast<std::size_t>(n));
  std::vector<std::vector<int>> neighbours;
  for (int a = 0; a < n; ++a) {
    Robot& r = run.robots[static_cast<std::size_t>(a)];
    r.graph = ExtractRobotGraph(graph, partition, a);
    r.view = MakeViewFromRobotGraph(r.graph, a, n);
    neighbours.push_back(r.view.neighbours);
    r.agent = std::make_unique<Agent>(r.view, n, MakeAgentOptions(options, step.step, false), lift);
    std::string error;
    EXPECT_TRUE(r.agent->Initialize(nullptr, &error)) << error;
  }
  InProcessNetwork network(neighbours, InProcessNetworkOptions{});
  std::vector<std::thread> threads;
  for (int a = 0; a < n; ++a) {
    Robot& r = run.robots[static_cast<std::size_t>(a)];
    r.endpoint = network.Endpoint(a);
    r.wire = std::make_unique<IdTranslatingTransport>(*r.endpoint, r.graph);
    AgentLoopOptions loop = LoopOptionsFrom(options, a, /*own_stop=*/true);
    if (!idle) loop.idle_after_same_values = 0;
    const double delay = a == late ? late_s : 0.0;
    threads.emplace_back([&r, loop, delay] {
      std::this_thread::sleep_for(std::chrono::duration<double>(delay));
      r.loop = RunAgentLoop(*r.agent, *r.wire, loop);
    });
  }
  for (std::thread& t : threads) t.join();

  const Index b = graph.dim() + 1;
  run.X = Matrix::Zero(options.rank, b * static_cast<Index>(graph.num_poses()));
  for (Robot& r : run.robots) {
    Matrix X_a;
    r.agent->CopyState(&X_a);
    for (std::size_t k = 0; k < r.view.own_poses.size(); ++k) {
      const long global = graph.IndexOf(r.graph.id(r.view.own_poses[k]));
      run.X.middleCols(static_cast<Index>(global) * b, b) = X_a.middleCols(static_cast<Index>(k) * b, b);
    }
  }
  return run;
}

SolveOptions Options() {
  SolveOptions o;
  o.rate_hz = 0.0;
  o.grad_tol = kGradTol;
  o.time_limit = kTimeLimitS;
  o.seed = 3;
  return o;
}

class AgentLoopTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    graph_ = new PoseGraph(ReadG2o(testing::DataPath("sim3_small/graph.g2o")));
    const CertifySummary c = SolveCertified(*graph_, CertifyOptions{});
    ASSERT_TRUE(c.certified);
    f_star_ = c.f_star;
  }
  static void TearDownTestSuite() { delete graph_; }
  static void ExpectOptimal(const TeamRun& run) {
    const TraceSample s = EvaluateLifted(LiftedProblem(*graph_), run.X, 0.0, 0);
    EXPECT_NEAR(s.lifted_cost, f_star_, kGapTol * f_star_);
    for (const Robot& r : run.robots) {
      EXPECT_EQ(TerminationName(r.loop.termination), "converged") << "robot " << r.view.robot << ": " << r.loop.message;
      EXPECT_GT(r.agent->updates(), 0u);
    }
  }
  static PoseGraph* graph_;
  static double f_star_;
};
PoseGraph* AgentLoopTest::graph_ = nullptr;
double AgentLoopTest::f_star_ = 0.0;

TEST_F(AgentLoopTest, PerRobotGraphsConvergeToTheCertifiedOptimum) {
  const TeamRun run = RunTeam(*graph_, Options(), -1, 0.0);
  ExpectOptimal(run);
  for (const Robot& r : run.robots) {
    EXPECT_TRUE(r.loop.ready_time.has_value()) << "robot " << r.view.robot << " never became ready";
  }
}

TEST_F(AgentLoopTest, ALateRobotJoinsAndTheTeamStillConverges) {
  const int late = 2;
  const TeamRun run = RunTeam(*graph_, Options(), late, kLateJoinS);
  ExpectOptimal(run);
  // Its neighbours could not optimise before its separators arrived (one network clock), and
  // it joined the frame the others had built (above: the team still reached f*).
  const Robot& joiner = run.robots[static_cast<std::size_t>(late)];
  ASSERT_FALSE(joiner.view.neighbours.empty());
  for (int n : joiner.view.neighbours) {
    const Robot& r = run.robots[static_cast<std::size_t>(n)];
    ASSERT_TRUE(r.loop.first_update_time.has_value()) << "robot " << n;
    EXPECT_GE(*r.loop.first_update_time, joiner.loop.start_time)
        << "robot " << n << " updated before its neighbour " << late << " had published anything";
  }
}

// A synchronous scheme would make everyone wait for the slowest robot (ratio 1); here the others
// keep their pace. With a clock the straggler's runs at rate / F, so the ratio is about F. Without
// one it idles (F - 1) times each pass; with 3 threads on 2 busy cores the others' passes take
// longer than the straggler's (it wakes with the scheduler's sleeper credit): measured ratios
// 4.3-6 for F = 10 at load 5-7, so that case asks for 3.
TEST_F(AgentLoopTest, AStragglerDoesNotHoldTheOthersBack) {
  constexpr double kFactor = 10.0;
  for (const double rate : {400.0, 0.0}) {
    const double kMinRatio = rate > 0.0 ? 5.0 : 3.0;
    SolveOptions o = Options();
    o.rate_hz = rate;
    o.grad_tol = 0.0;  // run to the limit
    o.time_limit = 1.0;
    o.straggle_robot = 1;
    o.straggle_factor = kFactor;
    // The spanning-tree start: the distributed chordal start steps when neighbour values change,
    // so a straggler paces it for everyone (with F = 10 it did not end within the second).
    o.init = InitMethod::kSpanningTree;
    // Without yielding: on a machine loaded by other processes a yielding robot hands its core
    // to them, which measures the machine, not the straggle.
    const TeamRun run = RunTeam(*graph_, o, -1, 0.0, /*idle=*/false);
    const double slow = static_cast<double>(run.robots[1].agent->updates());
    EXPECT_GT(slow, 0.0) << "rate " << rate;
    for (const Robot& r : run.robots) {
      if (r.view.robot == 1) continue;
      EXPECT_GE(static_cast<double>(r.agent->updates()), kMinRatio * slow)
          << "rate " << rate << ": robot " << r.view.robot << " did " << r.agent->updates() << ", the straggler " << slow;
    }
  }
}

}  // namespace
}  // namespace asapp
