// Tests of the `asapp` binary's eval subcommand, global flags and help, run as a real process.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/config.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using ::asapp::testing::CommandResult;
using ::asapp::testing::DataPath;
using ::asapp::testing::RunCli;
using ::asapp::testing::TempDir;
using ::asapp::testing::WriteFile;
using ::testing::HasSubstr;

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr double kSelfRmseTolerance = 1e-9;   // estimate against itself
constexpr double kRigidRmseTolerance = 1e-6;  // estimate against a rigidly moved copy
constexpr double kPerturbedRmseMinimum = 1e-3;

std::string Describe(const CommandResult& r) {
  return "exit " + std::to_string(r.exit_code) + "\nstdout:\n" + r.out + "\nstderr:\n" + r.err;
}

nlohmann::json ParseJson(const CommandResult& r) {
  try {
    return nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\n" << Describe(r);
    return nlohmann::json::object();
  }
}

// --- Bad graph files: exit 2 and `path:LINE: expected` ------------------------------------------

struct BadGraphCase {
  const char* name;
  std::string contents;
  int line;  // line the error must name
};

const std::string kEdge2 = "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n";
const std::string kInfo6 = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n";

std::vector<BadGraphCase> BadGraphCases() {
  return {
      {"no_edges", "VERTEX_SE2 0 0 0 0\n", 2},
      {"only_comments", "# nothing\n\n# here\n", 4},
      {"malformed_number", kEdge2 + "EDGE_SE2 1 2 x 0 0 1 0 0 1 0 1\n", 2},
      {"too_few_fields", "# c\n" + kEdge2 + "EDGE_SE2 1 2 1 0 0 1 0 0 1\n", 3},
      {"too_many_fields", kEdge2 + "EDGE_SE2 1 2 1 0 0 1 0 0 1 0 1 1\n", 2},
      {"nan", kEdge2 + "EDGE_SE2 1 2 nan 0 0 1 0 0 1 0 1\n", 2},
      {"inf", kEdge2 + "\n\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0 inf\n", 4},
      {"unknown_tag", kEdge2 + "LANDMARK 3 1 2\n", 2},
      {"not_positive_definite", kEdge2 + "EDGE_SE2 1 2 1 0 0 1 0 0 -1 0 1\n", 2},
      {"zero_quaternion", "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 0" + kInfo6, 1},
      {"self_loop", kEdge2 + "EDGE_SE2 2 2 1 0 0 1 0 0 1 0 1\n", 2},
      {"mixed_dimensions", kEdge2 + "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1" + kInfo6, 2},
      {"undeclared_vertex", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\n" + kEdge2 + "EDGE_SE2 1 4 1 0 0 1 0 0 1 0 1\n", 4},
      {"duplicate_vertex", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 0 1 0 0\n" + kEdge2, 2},
      {"disconnected", kEdge2 + "EDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n", 2},
      {"negative_id", kEdge2 + "EDGE_SE2 -1 0 1 0 0 1 0 0 1 0 1\n", 2},
  };
}

class EvalCliBadGraph : public ::testing::TestWithParam<BadGraphCase> {};

TEST_P(EvalCliBadGraph, ExitsTwoNamingFileAndLine) {
  const BadGraphCase& c = GetParam();
  const std::string path = WriteFile(TempDir(), std::string(c.name) + ".g2o", c.contents);
  const CommandResult r = RunCli({"eval", path, path});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr(path + ":" + std::to_string(c.line) + ": expected ")) << Describe(r);
  EXPECT_TRUE(r.out.empty()) << Describe(r);
}

INSTANTIATE_TEST_SUITE_P(Cases, EvalCliBadGraph, ::testing::ValuesIn(BadGraphCases()),
                         [](const ::testing::TestParamInfo<BadGraphCase>& info) { return std::string(info.param.name); });

TEST(EvalCli, BadEstimateNamesEstimateFileAndLine) {
  const std::string dir = TempDir();
  const std::string estimate = WriteFile(dir, "estimate.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 oops\n");
  const CommandResult r = RunCli({"eval", DataPath("tiny_2d.g2o"), estimate});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr(estimate + ":2: expected a number for theta, found 'oops'")) << Describe(r);
}

TEST(EvalCli, EstimateOfWrongDimensionIsRejected) {
  const CommandResult r = RunCli({"eval", DataPath("tiny_2d.g2o"), DataPath("tiny_3d.g2o")});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr(DataPath("tiny_3d.g2o") + ":2: expected a 2D estimate")) << Describe(r);
}

TEST(EvalCli, UnknownTagAcceptedWithFlag) {
  const std::string path = WriteFile(TempDir(), "tagged.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n" +
                                                                   std::string("LANDMARK 3 1 2\n") + kEdge2);
  const CommandResult r = RunCli({"eval", path, path, "--allow-unknown-tags", "--json"});
  EXPECT_EQ(r.exit_code, kExitOk) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr("LANDMARK")) << Describe(r);
}

TEST(EvalCli, MissingFileExitsTwo) {
  const std::string missing = TempDir() + "/missing.g2o";
  const CommandResult r = RunCli({"eval", missing, missing});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr(missing)) << Describe(r);
}

TEST(EvalCli, MissingReferenceExitsTwo) {
  const std::string missing = TempDir() + "/missing_ref.g2o";
  const CommandResult r = RunCli({"eval", DataPath("tiny_2d.g2o"), DataPath("tiny_2d.g2o"), "--reference", missing});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr(missing)) << Describe(r);
}

TEST(EvalCli, BadFlagExitsTwo) {
  const CommandResult sub = RunCli({"eval", DataPath("tiny_2d.g2o"), DataPath("tiny_2d.g2o"), "--no-such-flag"});
  EXPECT_EQ(sub.exit_code, kExitBadInput) << Describe(sub);
  EXPECT_THAT(sub.err, HasSubstr("--no-such-flag")) << Describe(sub);
  const CommandResult top = RunCli({"--no-such-flag"});
  EXPECT_EQ(top.exit_code, kExitBadInput) << Describe(top);
}

TEST(EvalCli, MissingPositionalArgumentExitsTwo) {
  const CommandResult r = RunCli({"eval", DataPath("tiny_2d.g2o")});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
  EXPECT_THAT(r.err, HasSubstr("ESTIMATE")) << Describe(r);
}

TEST(AsappCli, NoSubcommandExitsTwo) {
  const CommandResult r = RunCli({});
  EXPECT_EQ(r.exit_code, kExitBadInput) << Describe(r);
}

TEST(AsappCli, VersionPrintsVersionAndExitsZero) {
  const CommandResult r = RunCli({"--version"});
  EXPECT_EQ(r.exit_code, kExitOk) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr(std::string("asapp ") + ASAPP_VERSION_STRING)) << Describe(r);
}

TEST(AsappCli, HelpHasAnExample) {
  const CommandResult r = RunCli({"--help"});
  EXPECT_EQ(r.exit_code, kExitOk) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("Example")) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("eval")) << Describe(r);
}

TEST(EvalCli, HelpHasAnExample) {
  const CommandResult r = RunCli({"eval", "--help"});
  EXPECT_EQ(r.exit_code, kExitOk) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("Example")) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("--reference")) << Describe(r);
}

// --- Successful evaluations ------------------------------------------------------------------------

TEST(EvalCli, JsonHasTheContractKeys) {
  const CommandResult r = RunCli({"eval", DataPath("tiny_2d.g2o"), DataPath("tiny_2d.g2o"), "--json"});
  ASSERT_EQ(r.exit_code, kExitOk) << Describe(r);
  const nlohmann::json j = ParseJson(r);
  for (const char* key : {"cost", "gradnorm", "rotation_rmse_deg", "translation_rmse_m"}) {
    EXPECT_TRUE(j.contains(key)) << "missing key " << key << "\n" << r.out;
  }
  ASSERT_TRUE(j["cost"].is_number()) << r.out;
  EXPECT_GT(j["cost"].get<double>(), 0.0);
  ASSERT_TRUE(j["gradnorm"].is_number()) << r.out;
  EXPECT_GT(j["gradnorm"].get<double>(), 0.0);
  EXPECT_EQ(j.value("poses", 0), 12);
  EXPECT_EQ(j.value("edges", 0), 14);
}

TEST(EvalCli, PlainOutputListsCostAndGradnorm) {
  const CommandResult r = RunCli({"eval", DataPath("tiny_3d.g2o"), DataPath("tiny_3d.g2o")});
  ASSERT_EQ(r.exit_code, kExitOk) << Describe(r);
  EXPECT_THAT(r.out, HasSubstr("cost: ")) << r.out;
  EXPECT_THAT(r.out, HasSubstr("gradnorm: ")) << r.out;
}

// Runs eval on tiny_<d>d.g2o with `reference` and returns the two RMSEs.
std::pair<double, double> Rmses(const std::string& graph, const std::string& reference) {
  const CommandResult r = RunCli({"eval", graph, graph, "--reference", reference, "--json"});
  EXPECT_EQ(r.exit_code, kExitOk) << Describe(r);
  const nlohmann::json j = ParseJson(r);
  if (!j.contains("rotation_rmse_deg") || !j["rotation_rmse_deg"].is_number() ||
      !j.contains("translation_rmse_m") || !j["translation_rmse_m"].is_number()) {
    ADD_FAILURE() << "RMSEs missing or not numbers:\n" << r.out;
    return {-1.0, -1.0};
  }
  return {j["rotation_rmse_deg"].get<double>(), j["translation_rmse_m"].get<double>()};
}

// The graph's VERTEX estimate mapped through T, written as VERTEX lines to `path`.
void WriteTransformedEstimate(const std::string& graph_path, const Pose& T, const std::string& path,
                              std::size_t perturb_index = static_cast<std::size_t>(-1)) {
  const PoseGraph graph = ReadG2o(graph_path);
  Poses poses = graph.initial_estimate();
  for (std::size_t k = 0; k < poses.size(); ++k) {
    poses[k] = T * poses[k];
    if (k == perturb_index) {
      poses[k].t(0) += 0.5;
      const Matrix turn = graph.dim() == 2 ? Rotation2D(0.2)
                                           : Matrix(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix());
      poses[k].R = poses[k].R * turn;
    }
  }
  std::ostringstream out;
  WriteG2oPoses(out, graph, poses);
  std::ofstream file(path);
  file << out.str();
  ASSERT_TRUE(file.good()) << "cannot write " << path;
}

Pose SomeRigidTransform(int d) {
  if (d == 2) {
    Pose T{Rotation2D(1.1), Vector(2)};
    T.t << 4.0, -7.5;
    return T;
  }
  Pose T{Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix(), Vector(3)};
  T.t << -3.0, 2.0, 10.0;
  return T;
}

class EvalCliReference : public ::testing::TestWithParam<const char*> {};

TEST_P(EvalCliReference, SelfReferenceGivesZeroRmse) {
  const std::string graph = DataPath(GetParam());
  const auto [rot, trans] = Rmses(graph, graph);
  EXPECT_GE(rot, 0.0);
  EXPECT_LT(rot, kSelfRmseTolerance);
  EXPECT_GE(trans, 0.0);
  EXPECT_LT(trans, kSelfRmseTolerance);
}

TEST_P(EvalCliReference, RigidlyMovedReferenceGivesZeroRmse) {
  const std::string graph = DataPath(GetParam());
  const int d = ReadG2o(graph).dim();
  const std::string reference = TempDir() + "/moved.g2o";
  WriteTransformedEstimate(graph, SomeRigidTransform(d), reference);
  const auto [rot, trans] = Rmses(graph, reference);
  EXPECT_GE(rot, 0.0);
  EXPECT_LT(rot, kRigidRmseTolerance);
  EXPECT_GE(trans, 0.0);
  EXPECT_LT(trans, kRigidRmseTolerance);
}

TEST_P(EvalCliReference, PerturbedReferenceGivesPositiveRmse) {
  const std::string graph = DataPath(GetParam());
  const int d = ReadG2o(graph).dim();
  const std::string reference = TempDir() + "/perturbed.g2o";
  WriteTransformedEstimate(graph, SomeRigidTransform(d), reference, /*perturb_index=*/3);
  const auto [rot, trans] = Rmses(graph, reference);
  EXPECT_GT(rot, kPerturbedRmseMinimum);
  EXPECT_GT(trans, kPerturbedRmseMinimum);
}

INSTANTIATE_TEST_SUITE_P(Graphs, EvalCliReference, ::testing::Values("tiny_2d.g2o", "tiny_3d.g2o"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return std::string(info.param).substr(0, 7);
                         });

}  // namespace
}  // namespace asapp
