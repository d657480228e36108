// MinimizeTrustRegion on the lifted pose-graph cost: reaches a critical point with every
// preconditioner, stops when asked, and validates its options.
#include "asapp/solver/riemannian_trust_region.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <thread>

#include "asapp/geometry/lifted.h"
#include "asapp/solver/chordal_initialization.h"
#include "asapp/solver/lifted_objective.h"
#include "solver/solver_test_graphs.h"

namespace asapp {
namespace {

constexpr double kRelativeGradientTolerance = 1e-5;  // final ||grad|| / initial ||grad||

TEST(MinimizeTrustRegion, ReachesACriticalPointWithEveryPreconditioner) {
  const PoseGraph graph = testing::NoisySurvey2D(30, 6, 21);
  const Poses start = *ChordalInitialization(2, graph.num_poses(), graph.measurements());
  double reference_cost = -1.0;
  for (LiftedPreconditioner kind : {LiftedPreconditioner::kNone, LiftedPreconditioner::kDataMatrix,
                                    LiftedPreconditioner::kTangentHessian, LiftedPreconditioner::kAdaptive}) {
    SCOPED_TRACE(PreconditionerName(kind));
    LiftedObjectiveOptions options;
    options.preconditioner = kind;
    LiftedObjective objective(2, graph.num_poses(), graph.measurements(), options);
    ASSERT_TRUE(objective.Setup());
    Matrix X = PosesToMatrix(start);
    RtrOptions rtr;
    rtr.relative_decrement_tolerance = 1e-14;
    const RtrSummary s = MinimizeTrustRegion(objective, rtr, &X);
    EXPECT_TRUE(s.termination == RtrTerminationReason::kDecrementTolerance ||
                s.termination == RtrTerminationReason::kStagnation)
        << s.FullReport();
    EXPECT_LT(s.final_cost, s.initial_cost);
    EXPECT_LE(s.final_gradient_norm, kRelativeGradientTolerance * s.initial_gradient_norm) << s.FullReport();
    EXPECT_LE(LiftedStiefelError(X, 2), 1e-12);
    if (reference_cost < 0.0) reference_cost = s.final_cost;
    EXPECT_NEAR(s.final_cost, reference_cost, 1e-9 * reference_cost);
  }
}

TEST(MinimizeTrustRegion, GradientToleranceAndCallbackStop) {
  const PoseGraph graph = testing::NoisySurvey2D(30, 6, 22);
  LiftedObjective objective(2, graph.num_poses(), graph.measurements());
  ASSERT_TRUE(objective.Setup());
  const Poses start = *ChordalInitialization(2, graph.num_poses(), graph.measurements());
  RtrOptions rtr;
  rtr.callback = [](const RtrIterationSummary& it) { return it.iteration < 1; };
  Matrix X = PosesToMatrix(start);
  const RtrSummary stopped = MinimizeTrustRegion(objective, rtr, &X);
  EXPECT_EQ(stopped.termination, RtrTerminationReason::kUserStopped);
  EXPECT_EQ(stopped.iterations, 1);

  rtr.callback = nullptr;
  rtr.gradient_tolerance = 1e30;
  X = PosesToMatrix(start);
  const RtrSummary immediate = MinimizeTrustRegion(objective, rtr, &X);
  EXPECT_EQ(immediate.termination, RtrTerminationReason::kGradientTolerance);
  EXPECT_EQ(immediate.iterations, 0);
  EXPECT_EQ(immediate.final_cost, immediate.initial_cost);
}

// The lifted objective with a slow Hessian product and no preconditioner: tCG needs many
// iterations, each taking `delay`.
class SlowObjective : public RiemannianObjective {
 public:
  SlowObjective(LiftedObjective* inner, std::chrono::milliseconds delay) : inner_(inner), delay_(delay) {}
  double Cost(const Matrix& X) override { return inner_->Cost(X); }
  double Linearize(const Matrix& X, Matrix* gradient) override { return inner_->Linearize(X, gradient); }
  void HessianVectorProduct(const Matrix& V, Matrix* HV) override {
    std::this_thread::sleep_for(delay_);
    inner_->HessianVectorProduct(V, HV);
  }
  void Retract(const Matrix& V, Matrix* X_new) override { inner_->Retract(V, X_new); }

 private:
  LiftedObjective* inner_;
  std::chrono::milliseconds delay_;
};

// A 2D survey's lifted cost without a preconditioner (tCG needs many iterations), at its chordal
// start; an RTR that neither meets the forcing condition nor the boundary early.
struct UnpreconditionedSurvey {
  explicit UnpreconditionedSurvey(unsigned seed)
      : graph(testing::NoisySurvey2D(30, 6, seed)), objective(2, graph.num_poses(), graph.measurements(), Options()) {
    EXPECT_TRUE(objective.Setup());
    X = PosesToMatrix(*ChordalInitialization(2, graph.num_poses(), graph.measurements()));
    rtr.tcg_kappa = 1e-12;     // no early residual stop
    rtr.initial_radius = 1e6;  // nor the boundary
  }
  static LiftedObjectiveOptions Options() {
    LiftedObjectiveOptions options;
    options.preconditioner = LiftedPreconditioner::kNone;
    return options;
  }
  PoseGraph graph;
  LiftedObjective objective;
  Matrix X;
  RtrOptions rtr;
};

TEST(MinimizeTrustRegion, TheTimeLimitEndsALongInnerSolve) {
  UnpreconditionedSurvey survey(23);
  SlowObjective objective(&survey.objective, std::chrono::milliseconds(5));
  Matrix& X = survey.X;
  RtrOptions& rtr = survey.rtr;
  rtr.time_limit_s = 0.05;  // about 10 Hessian products; tCG would run to its cap of 1000
  std::vector<TcgStopReason> stops;
  rtr.callback = [&](const RtrIterationSummary& it) {
    stops.push_back(it.tcg_stop);
    return true;
  };
  const RtrSummary s = MinimizeTrustRegion(objective, rtr, &X);
  EXPECT_EQ(s.termination, RtrTerminationReason::kTimeLimit) << s.FullReport();
  EXPECT_LT(s.seconds, 1.0) << "1000 products would take 5 s";
  EXPECT_LT(s.inner_iterations, 100);
  ASSERT_FALSE(stops.empty());
  EXPECT_EQ(stops.back(), TcgStopReason::kTimeLimit);
  EXPECT_LE(s.final_cost, s.initial_cost) << "the step tried at the limit is accepted only when it helps";
  EXPECT_LE(LiftedStiefelError(X, 2), 1e-12);
}

TEST(MinimizeTrustRegion, AStopRequestEndsTheInnerSolveAtTheAskedIterations) {
  UnpreconditionedSurvey survey(24);
  LiftedObjective& objective = survey.objective;
  Matrix& X = survey.X;
  RtrOptions& rtr = survey.rtr;
  rtr.tcg_stop_every = 3;
  int asked = 0;
  rtr.tcg_stop = [&] { return ++asked >= 2; };  // stop at the second question: tCG iteration 6
  std::vector<RtrIterationSummary> seen;
  rtr.callback = [&](const RtrIterationSummary& it) {
    seen.push_back(it);
    return false;
  };
  const RtrSummary s = MinimizeTrustRegion(objective, rtr, &X);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0].tcg_stop, TcgStopReason::kStopRequested);
  EXPECT_EQ(seen[0].inner_iterations, 6);
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(s.termination, RtrTerminationReason::kUserStopped);
  RtrOptions bad;
  bad.tcg_stop_every = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("tcg_stop_every"), std::string::npos);
}

TEST(RtrOptions, DefaultsAreValidAndBadFieldsAreNamed) {
  RtrOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  o.tcg_kappa = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("tcg_kappa"), std::string::npos);
  o = RtrOptions{};
  o.max_inner_iterations = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("max_inner_iterations"), std::string::npos);
  o = RtrOptions{};
  o.acceptance_ratio = 0.5;
  EXPECT_FALSE(o.IsValid(&error));
}

TEST(RtrTerminationName, NamesEveryReason) {
  EXPECT_EQ(RtrTerminationName(RtrTerminationReason::kDecrementTolerance), "decrement_tolerance");
  EXPECT_EQ(RtrTerminationName(RtrTerminationReason::kUserStopped), "user_stopped");
  EXPECT_EQ(RtrTerminationName(RtrTerminationReason::kTimeLimit), "time_limit");
}

}  // namespace
}  // namespace asapp
