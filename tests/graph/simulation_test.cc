#include "asapp/graph/simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "asapp/common/errors.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/partition.h"
#include "asapp/graph/symbol_key.h"
#include "asapp/problem/evaluation.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using testing::ReadText;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kExact = 1e-12;          // algebraic identities (weights, round trips)
constexpr double kRoundTrip = 1e-12;      // g2o text with 17 significant digits
constexpr double kRadiusSlack = 1e-9;     // same slack as the simulator's radius test
// Statistical checks allow this many standard errors of the sample mean: a false failure has
// probability below 1e-6 for a Gaussian mean, and the seeds are fixed anyway.
constexpr double kSigmas = 5.0;
// Relative standard deviation of ||x||^2 for x ~ N(0, s^2 I3) (a scaled chi^2_3: var 2*3, mean 3).
// The squared Langevin angle in the small-noise limit has the same law (theta^2 = |w|^2).
const double kChi3RelStd = std::sqrt(2.0 / 3.0);

// The committed small scenario (data/sim3_small) and its options.
SimulationOptions SmallOptions() {
  SimulationOptions o;
  o.robots = 3;
  o.poses_per_robot = 20;
  return o;
}

std::string GraphText(const SimulatedScenario& s) {
  std::ostringstream out;
  WriteG2o(out, s.graph);
  return out.str();
}

std::string TruthText(const SimulatedScenario& s) {
  std::ostringstream out;
  WriteG2oPoses(out, s.graph, s.ground_truth);
  return out.str();
}

bool IsOdometry(const SimulationOptions& o, const RelativeMeasurement& m) {
  const std::size_t P = static_cast<std::size_t>(o.poses_per_robot);
  return m.i / P == m.j / P && m.j == m.i + 1;
}

// E[g(theta)] under the isotropic Langevin angle density h(theta) ∝ (1 - cos theta)
// exp(-2 kappa (1 - cos theta)) on [0, pi], by composite Simpson quadrature.
double LangevinAngleMean(double kappa, const std::function<double(double)>& g) {
  constexpr int kIntervals = 200000;  // h is smooth; peaks near theta ~ 1/sqrt(kappa) >= 0.03
  const double step = kPi / kIntervals;
  double num = 0.0, den = 0.0;
  for (int k = 0; k <= kIntervals; ++k) {
    const double theta = k * step;
    const double u = 1.0 - std::cos(theta);
    const double w = (k == 0 || k == kIntervals) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    const double h = u * std::exp(-2.0 * kappa * u);
    num += w * h * g(theta);
    den += w * h;
  }
  return num / den;
}

TEST(SimulationOptions, DefaultsAreValidAndThePapers) {
  const SimulationOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error)) << error;
  EXPECT_EQ(o.robots, 5);
  EXPECT_EQ(o.poses_per_robot, 100);
  EXPECT_EQ(o.loop_closure_probability, 0.3);
  EXPECT_EQ(o.loop_closure_radius, 1.0);
  EXPECT_EQ(o.rotation_noise_deg, 2.0);
  EXPECT_EQ(o.translation_noise_m, 0.05);
  std::ostringstream printed;
  printed << o;
  EXPECT_NE(printed.str().find("poses_per_robot = 100"), std::string::npos) << printed.str();
}

TEST(SimulationOptions, RejectsOutOfRangeFields) {
  const std::vector<std::pair<std::string, std::function<void(SimulationOptions&)>>> cases = {
      {"robots", [](SimulationOptions& o) { o.robots = 0; }},
      {"robots", [](SimulationOptions& o) { o.robots = 27; }},
      {"poses_per_robot", [](SimulationOptions& o) { o.poses_per_robot = 1; }},
      {"poses_per_robot", [](SimulationOptions& o) { o.poses_per_robot = 4; }},  // < row_length
      {"grid_spacing", [](SimulationOptions& o) { o.grid_spacing = 0.0; }},
      {"row_length", [](SimulationOptions& o) { o.row_length = 0; }},
      {"loop_closure_probability", [](SimulationOptions& o) { o.loop_closure_probability = 1.5; }},
      {"loop_closure_probability", [](SimulationOptions& o) { o.loop_closure_probability = -0.1; }},
      {"loop_closure_radius", [](SimulationOptions& o) { o.loop_closure_radius = 0.5; }},
      {"rotation_noise_deg", [](SimulationOptions& o) { o.rotation_noise_deg = 0.0; }},
      {"rotation_noise_deg", [](SimulationOptions& o) { o.rotation_noise_deg = 120.0; }},
      {"translation_noise_m", [](SimulationOptions& o) { o.translation_noise_m = -1.0; }},
      {"translation_noise_m", [](SimulationOptions& o) { o.translation_noise_m = std::nan(""); }},
      // Regression: tiny noise gave kappa = inf (an internal check aborted the sampler) or tau =
      // inf (written to graph.g2o, which then did not read back).
      {"rotation_noise_deg", [](SimulationOptions& o) { o.rotation_noise_deg = 1e-200; }},
      {"translation_noise_m", [](SimulationOptions& o) { o.translation_noise_m = 1e-200; }},
      {"translation_noise_m", [](SimulationOptions& o) { o.translation_noise_m = 1e-16; }},  // tau = 1e32
  };
  for (const auto& [field, spoil] : cases) {
    SimulationOptions o;
    spoil(o);
    std::string error;
    EXPECT_FALSE(o.IsValid(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << "message '" << error << "' should name " << field;
    EXPECT_THROW(SimulateScenario(o), InvalidInput) << field;
  }
  SimulationOptions single;
  single.robots = 1;
  single.poses_per_robot = 3;  // fewer than a row is fine without neighbours
  EXPECT_TRUE(single.IsValid(nullptr));
}

TEST(SimulateScenario, CountsMatchTheOptions) {
  const SimulationOptions o;
  const SimulatedScenario s = SimulateScenario(o);
  EXPECT_EQ(s.graph.dim(), 3);
  EXPECT_EQ(s.graph.num_poses(), 500u);
  EXPECT_EQ(s.ground_truth.size(), 500u);
  EXPECT_FALSE(s.graph.has_initial_estimate());
  EXPECT_EQ(s.odometry_edges, 5u * 99u);
  std::size_t odometry = 0, intra = 0, inter = 0;
  for (const RelativeMeasurement& m : s.graph.measurements()) {
    if (IsOdometry(o, m)) {
      ++odometry;
    } else if (m.i / 100 == m.j / 100) {
      ++intra;
    } else {
      ++inter;
    }
  }
  EXPECT_EQ(odometry, s.odometry_edges);
  EXPECT_EQ(intra, s.intra_robot_loop_closures);
  EXPECT_EQ(inter, s.inter_robot_loop_closures);
  EXPECT_EQ(s.graph.num_measurements(), odometry + intra + inter);
  EXPECT_GT(intra, 0u);
  EXPECT_GT(inter, 0u);
  EXPECT_EQ(s.forced_loop_closures, 0u) << "seed 1 links every pair of neighbours by chance";
  // Candidates per robot: 235 grid-neighbour pairs of a 5x5x4 slab minus 99 odometry = 136; between
  // neighbouring robots a 5x4 face = 20. Kept with p = 0.3: expect 204 intra and 24 inter closures;
  // allow 5 binomial standard deviations.
  const double intra_mean = 5 * 136 * 0.3, inter_mean = 4 * 20 * 0.3;
  EXPECT_NEAR(static_cast<double>(intra), intra_mean, kSigmas * std::sqrt(intra_mean * 0.7));
  EXPECT_NEAR(static_cast<double>(inter), inter_mean, kSigmas * std::sqrt(inter_mean * 0.7));
}

TEST(SimulateScenario, EdgesJoinPosesWithinTheRadius) {
  const SimulationOptions o;
  const SimulatedScenario s = SimulateScenario(o);
  std::set<std::pair<std::size_t, std::size_t>> seen;
  for (const RelativeMeasurement& m : s.graph.measurements()) {
    const double dist = (s.ground_truth[m.i].t - s.ground_truth[m.j].t).norm();
    EXPECT_LT(m.i, m.j);
    EXPECT_TRUE(seen.emplace(m.i, m.j).second) << "duplicate edge " << m.i << " " << m.j;
    if (IsOdometry(o, m)) {
      EXPECT_NEAR(dist, o.grid_spacing, kExact) << "odometry step " << m.i;
    } else {
      EXPECT_LE(dist, o.loop_closure_radius * (1.0 + kRadiusSlack)) << "loop closure " << m.i << " " << m.j;
      // Robots sit side by side: closures only between the same or neighbouring robots.
      EXPECT_LE(m.j / 100 - m.i / 100, 1u);
    }
  }
  // Every true rotation is a yaw and the trajectory is a continuous 1 m lawn-mower path.
  for (const Pose& p : s.ground_truth) {
    EXPECT_NEAR((p.R.transpose() * p.R - Matrix::Identity(3, 3)).norm(), 0.0, kExact);
    EXPECT_NEAR(p.R(2, 2), 1.0, kExact);
  }
}

TEST(SimulateScenario, KeysAreRobotSymbolsAndPartitionIntoRobots) {
  const SimulatedScenario s = SimulateScenario(SimulationOptions{});
  ASSERT_TRUE(s.graph.HasSymbolKeys());
  for (std::size_t k = 0; k < s.graph.num_poses(); ++k) {
    EXPECT_EQ(SymbolLetter(s.graph.id(k)), static_cast<char>('a' + k / 100));
    EXPECT_EQ(SymbolIndex(s.graph.id(k)), k % 100);
  }
  const Partition p = PartitionBySymbolKeys(s.graph);
  ASSERT_EQ(p.num_robots, 5);
  for (int r = 0; r < 5; ++r) {
    EXPECT_EQ(p.poses_of_robot[static_cast<std::size_t>(r)].size(), 100u);
    EXPECT_EQ(p.robot_letters[static_cast<std::size_t>(r)], static_cast<char>('a' + r));
  }
}

TEST(SimulateScenario, GraphIsConnectedEvenWhenDrawsLeaveRobotsApart) {
  EXPECT_EQ(SimulateScenario(SimulationOptions{}).graph.NumConnectedComponents(), 1u);
  // With p = 0 no closure is drawn; ensure_connected then links each neighbouring pair once.
  SimulationOptions o = SmallOptions();
  o.loop_closure_probability = 0.0;
  const SimulatedScenario forced = SimulateScenario(o);
  EXPECT_EQ(forced.graph.NumConnectedComponents(), 1u);
  EXPECT_EQ(forced.forced_loop_closures, 2u);
  EXPECT_EQ(forced.inter_robot_loop_closures, 2u);
  EXPECT_EQ(forced.intra_robot_loop_closures, 0u);
  o.ensure_connected = false;
  EXPECT_EQ(SimulateScenario(o).graph.NumConnectedComponents(), 3u);
}

TEST(SimulateScenario, InformationMatrixGivesKappaAndTau) {
  const SimulationOptions o;
  const SimulatedScenario s = SimulateScenario(o);
  const double sigma_r = o.rotation_noise_deg * kDegToRad, sigma_t = o.translation_noise_m;
  const double kappa = 1.0 / (2.0 * sigma_r * sigma_r), tau = 1.0 / (sigma_t * sigma_t);
  const std::string text = GraphText(s);
  // The written 6x6 information is diag((1/sigma_t^2) I3, (1/sigma_R^2) I3): check the first line.
  std::istringstream first(text.substr(0, text.find('\n')));
  std::string tag;
  std::uint64_t a = 0, b = 0;
  first >> tag >> a >> b;
  ASSERT_EQ(tag, "EDGE_SE3:QUAT");
  double value = 0.0;
  for (int k = 0; k < 7; ++k) first >> value;
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) {
      ASSERT_TRUE(first >> value);
      const double expected = r != c ? 0.0 : (r < 3 ? tau : 1.0 / (sigma_r * sigma_r));
      testing::ExpectRelativeClose(value, expected, kExact, "information entry");
    }
  // The reader's formulas give back kappa = 1/(2 sigma_R^2) and tau = 1/sigma_t^2, and the
  // measurements survive the text round trip.
  std::istringstream in(text);
  const PoseGraph read = ReadG2o(in, "simulated");
  ASSERT_EQ(read.num_measurements(), s.graph.num_measurements());
  EXPECT_EQ(read.ids(), s.graph.ids());
  for (std::size_t e = 0; e < read.num_measurements(); ++e) {
    const RelativeMeasurement &m = read.measurements()[e], &ref = s.graph.measurements()[e];
    ASSERT_EQ(m.i, ref.i);
    ASSERT_EQ(m.j, ref.j);
    testing::ExpectRelativeClose(m.kappa / kappa, 1.0, kExact, "kappa");
    testing::ExpectRelativeClose(m.tau / tau, 1.0, kExact, "tau");
    EXPECT_LE((m.R - ref.R).norm(), kRoundTrip);
    EXPECT_LE((m.t - ref.t).norm(), kRoundTrip);
  }
}

TEST(SampleIsotropicLangevin, MatchesTheExactAngleDensity) {
  // Small noise (the paper's 2 deg) and large noise (50 deg), where the small-angle law
  // theta^2 ~ sigma^2 chi^2_3 is visibly wrong: the sampler must follow the exact density.
  for (const double sigma_deg : {2.0, 50.0}) {
    SCOPED_TRACE("sigma_deg " + std::to_string(sigma_deg) + ", seed 7");
    std::mt19937_64 rng(7);
    const double kappa = LangevinConcentration(sigma_deg * kDegToRad);
    constexpr int kSamples = 40000;
    double sum_theta2 = 0.0, sum_theta2_sq = 0.0;
    Eigen::Vector3d sum_w = Eigen::Vector3d::Zero();
    for (int k = 0; k < kSamples; ++k) {
      const Matrix R = SampleIsotropicLangevin(kappa, rng);
      ASSERT_NEAR((R.transpose() * R - Matrix::Identity(3, 3)).norm(), 0.0, kExact);
      ASSERT_NEAR(R.determinant(), 1.0, kExact);
      const Eigen::AngleAxisd aa{Eigen::Matrix3d(R)};
      const double theta2 = aa.angle() * aa.angle();
      sum_theta2 += theta2;
      sum_theta2_sq += theta2 * theta2;
      sum_w += aa.angle() * aa.axis();
    }
    const double mean = sum_theta2 / kSamples;
    const double std_error = std::sqrt((sum_theta2_sq / kSamples - mean * mean) / kSamples);
    const double expected = LangevinAngleMean(kappa, [](double t) { return t * t; });
    EXPECT_NEAR(mean, expected, kSigmas * std_error);
    // Isotropy: the mean rotation vector is zero (each component has variance E[theta^2] / 3).
    const double w_std_error = std::sqrt(expected / 3.0 / kSamples);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(sum_w(a) / kSamples, 0.0, kSigmas * w_std_error) << "axis " << a;
    if (sigma_deg > 10.0) {
      const double sigma = sigma_deg * kDegToRad;
      EXPECT_GT(std::abs(3.0 * sigma * sigma - expected), 10.0 * kSigmas * std_error)
          << "the large-noise case should tell the exact law from the small-angle one";
    } else {
      const double sigma = sigma_deg * kDegToRad;
      testing::ExpectRelativeClose(expected / (3.0 * sigma * sigma), 1.0, 1e-2, "small-noise limit");
    }
  }
}

TEST(SimulateScenario, NoiseHasTheSpecifiedStatistics) {
  // A larger team for sharper statistics (about 3000 edges).
  SimulationOptions o;
  o.poses_per_robot = 400;
  o.seed = 11;
  SCOPED_TRACE("seed 11");
  const SimulatedScenario s = SimulateScenario(o);
  const double sigma_t = o.translation_noise_m, kappa = LangevinConcentration(o.rotation_noise_deg * kDegToRad);
  double sum_t2 = 0.0, sum_theta2 = 0.0;
  for (const RelativeMeasurement& m : s.graph.measurements()) {
    const Pose T = s.ground_truth[m.i].Inverse() * s.ground_truth[m.j];
    sum_t2 += (m.t - T.t).squaredNorm();
    const double theta = GeodesicAngle(T.R, m.R);
    sum_theta2 += theta * theta;
  }
  const double m = static_cast<double>(s.graph.num_measurements());
  // E||t_eps||^2 = 3 sigma_t^2; its sample mean has relative standard error sqrt(2/3) / sqrt(m).
  const double rel_tol = kSigmas * kChi3RelStd / std::sqrt(m);
  testing::ExpectRelativeClose(sum_t2 / m / (3.0 * sigma_t * sigma_t), 1.0, rel_tol, "translation MSE");
  // E[theta^2] of the exact Langevin law (≈ 3 sigma_R^2, RMS angle ≈ 3.46 deg); same error scaling.
  const double expected_theta2 = LangevinAngleMean(kappa, [](double t) { return t * t; });
  testing::ExpectRelativeClose(sum_theta2 / m / expected_theta2, 1.0, rel_tol, "rotation mean squared angle");
}

TEST(SimulateScenario, GroundTruthCostIsAsExpected) {
  // At the ground truth, edge e costs f_e = kappa ||R_j - R_i Rtilde||_F^2 + tau ||t_j - t_i - R_i ttilde||^2
  // with Rtilde = R_ij R_eps and R_i^T R_j = R_ij, so the rotation term is
  //   kappa ||I - R_eps||_F^2 = 2 kappa (3 - tr R_eps) = 4 kappa (1 - cos theta),
  // and R_i ttilde = t_j - t_i + R_i t_eps, so the translation term is tau ||t_eps||^2 ~ chi^2_3.
  // Hence E[f_e] = 3 + 4 kappa E[1 - cos theta]. For small noise 1 - cos theta ≈ theta^2 / 2 with
  // theta^2 ≈ chi^2_3 / (2 kappa), so 4 kappa (1 - cos theta) ≈ chi^2_3 too: E[f_e] ≈ 6 and
  // Var[f_e] ≈ 12. The total over m independent edges is within 5 sqrt(12 m) of its mean.
  const SimulationOptions o;
  const SimulatedScenario s = SimulateScenario(o);
  const double kappa = LangevinConcentration(o.rotation_noise_deg * kDegToRad);
  const double m = static_cast<double>(s.graph.num_measurements());
  const double per_edge = 3.0 + 4.0 * kappa * LangevinAngleMean(kappa, [](double t) { return 1.0 - std::cos(t); });
  EXPECT_NEAR(per_edge, 6.0, 0.01);
  const double cost = MleCost(s.graph, s.ground_truth);
  EXPECT_NEAR(cost, per_edge * m, kSigmas * std::sqrt(12.0 * m)) << "ground-truth cost over " << m << " edges";
}

TEST(SimulateScenario, SameSeedSameTextOtherSeedOtherText) {
  SimulationOptions o = SmallOptions();
  const SimulatedScenario a = SimulateScenario(o), b = SimulateScenario(o);
  EXPECT_EQ(GraphText(a), GraphText(b));
  EXPECT_EQ(TruthText(a), TruthText(b));
  o.seed = 2;
  const SimulatedScenario c = SimulateScenario(o);
  EXPECT_NE(GraphText(a), GraphText(c));
  EXPECT_EQ(TruthText(a), TruthText(c)) << "the ground truth does not depend on the seed";
  // Changing only the noise keeps the edges (coin flips come before the noise draws).
  o.seed = 1;
  o.rotation_noise_deg = 5.0;
  const SimulatedScenario d = SimulateScenario(o);
  ASSERT_EQ(d.graph.num_measurements(), a.graph.num_measurements());
  for (std::size_t e = 0; e < d.graph.num_measurements(); ++e) {
    EXPECT_EQ(d.graph.measurements()[e].i, a.graph.measurements()[e].i);
    EXPECT_EQ(d.graph.measurements()[e].j, a.graph.measurements()[e].j);
  }
}

TEST(SimulateScenario, CommittedDataMatchesTheGenerator) {
  struct Case {
    std::string dir;
    SimulationOptions options;
  };
  for (const Case& c : {Case{"sim5", SimulationOptions{}}, Case{"sim3_small", SmallOptions()}}) {
    SCOPED_TRACE(c.dir);
    const SimulatedScenario s = SimulateScenario(c.options);
    const std::string graph_path = testing::DataPath(c.dir + "/graph.g2o");
    const std::string truth_path = testing::DataPath(c.dir + "/ground_truth.g2o");
    ASSERT_TRUE(std::filesystem::exists(graph_path)) << graph_path;
    EXPECT_TRUE(ReadText(graph_path) == GraphText(s))
        << graph_path << " differs from the generator: rerun the command in data/README.md";
    EXPECT_TRUE(ReadText(truth_path) == TruthText(s)) << truth_path << " differs from the generator";
    const PoseGraph g = ReadG2o(graph_path);
    EXPECT_EQ(g.num_poses(), s.graph.num_poses());
    EXPECT_EQ(ReadG2oEstimate(truth_path, g).size(), g.num_poses());
  }
}

TEST(SimulateCommand, WritesReadableFiles) {
  const std::string dir = testing::TempDir() + "/out";
  const testing::CommandResult r =
      testing::RunCli({"simulate", "--robots", "3", "--poses-per-robot", "20", "--out", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("inter_robot_loop_closures"), std::string::npos) << r.out;
  const PoseGraph g = ReadG2o(dir + "/graph.g2o");
  EXPECT_EQ(g.num_poses(), 60u);
  EXPECT_FALSE(g.has_initial_estimate());
  const Poses truth = ReadG2oEstimate(dir + "/ground_truth.g2o", g);
  EXPECT_EQ(truth.size(), 60u);
  // The CLI writes what the library generates.
  EXPECT_TRUE(ReadText(dir + "/graph.g2o") == GraphText(SimulateScenario(SmallOptions())));

  const testing::CommandResult noisy = testing::RunCli(
      {"simulate", "--robots", "2", "--poses-per-robot", "10", "--seed", "3", "--loop-closure-probability", "0.5",
       "--rotation-noise-deg", "1", "--translation-noise-m", "0.1", "--out", dir + "/b", "--json"});
  ASSERT_EQ(noisy.exit_code, 0) << noisy.err;
  EXPECT_NE(noisy.out.find("\"poses\": 20"), std::string::npos) << noisy.out;
  const PoseGraph gb = ReadG2o(dir + "/b/graph.g2o");
  testing::ExpectRelativeClose(gb.measurements()[0].tau, 100.0, kExact, "tau from --translation-noise-m");
}

TEST(SimulateCommand, BadFlagsExitTwo) {
  const std::string dir = testing::TempDir();
  const std::vector<std::vector<std::string>> bad = {
      {"simulate", "--robots", "0", "--out", dir},
      {"simulate", "--robots", "many", "--out", dir},
      {"simulate", "--poses-per-robot", "1", "--out", dir},
      {"simulate", "--loop-closure-probability", "1.5", "--out", dir},
      {"simulate", "--rotation-noise-deg", "0", "--out", dir},
      {"simulate", "--rotation-noise-deg", "1e-200", "--out", dir},  // used to abort (rc 134)
      {"simulate", "--robots", "3"},  // --out is required
      {"simulate", "--no-such-flag", "--out", dir},
  };
  for (const auto& args : bad) {
    const testing::CommandResult r = testing::RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << args[1] << " " << args[2] << "\n" << r.err;
    EXPECT_FALSE(r.err.empty());
  }
  const testing::CommandResult r = testing::RunCli({"simulate", "--robots", "0", "--out", dir});
  EXPECT_NE(r.err.find("robots must be in [1, 26]"), std::string::npos) << r.err;
  const testing::CommandResult help = testing::RunCli({"simulate", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("Example"), std::string::npos) << help.out;
}

}  // namespace
}  // namespace asapp
