// Tests of the g2o reader: one case per kind of bad input (with its file:line text), and the
// positive behaviours of the format (comments, duplicates, sparse ids, weights, estimates, keys).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "asapp/common/errors.h"
#include "asapp/geometry/rotation.h"
#include "asapp/graph/g2o_io.h"
#include "asapp/graph/symbol_key.h"
#include "testing/test_util.h"

namespace asapp {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double kTolerance = 1e-12;  // algebraic identities and exact parsing
constexpr const char* kName = "name.g2o";

// Well-formed lines used to build the cases.
const std::string kEdge2 = "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1";
const std::string kIdentityInfo6 = "1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1";
const std::string kEdge3 = "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 " + kIdentityInfo6;

PoseGraph Read(const std::string& text, const G2oReadOptions& options = {}) {
  std::istringstream in(text);
  return ReadG2o(in, kName, options);
}

// what() of the error ReadG2o throws on `text`, or a marker that matches no expectation.
std::string ReadError(const std::string& text, const G2oReadOptions& options = {}) {
  try {
    Read(text, options);
  } catch (const ParseError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<not a ParseError: ") + e.what() + ">";
  }
  return "<no error>";
}

// --- Bad input ---------------------------------------------------------------------------------

TEST(ReadG2o, MissingFileNamesThePath) {
  const std::string path = asapp::testing::TempDir() + "/does_not_exist.g2o";
  try {
    ReadG2o(path);
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), StartsWith(path + ": expected a readable g2o file, found 'cannot open"));
    EXPECT_EQ(e.line(), 0u);
  }
}

TEST(ReadG2o, GraphWithoutEdgesIsRejectedAtEndOfFile) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n"),
            "name.g2o:3: expected at least one edge (EDGE_SE2 or EDGE_SE3:QUAT), found 'end of file'");
}

TEST(ReadG2o, EmptyStreamIsRejectedAtLineOne) {
  EXPECT_THAT(ReadError(""), StartsWith("name.g2o:1: expected at least one edge"));
}

TEST(ReadG2o, OnlyCommentsAndBlankLinesIsRejected) {
  EXPECT_THAT(ReadError("# a comment\n\n   \n# another\n"),
              StartsWith("name.g2o:5: expected at least one edge"));
}

TEST(ReadG2o, MalformedNumberNamesTheField) {
  EXPECT_EQ(ReadError("# header\n" + kEdge2 + "\nEDGE_SE2 1 2 1.0x 0 0 1 0 0 1 0 1\n"),
            "name.g2o:3: expected a number for dx, found '1.0x'");
}

TEST(ReadG2o, MalformedInformationEntryIsRejected) {
  EXPECT_EQ(ReadError("EDGE_SE2 0 1 1 0 0 1 0 0 one 0 1\n"),
            "name.g2o:1: expected a number for an information matrix entry, found 'one'");
}

TEST(ReadG2o, TooFewFieldsIsRejected) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0\n"),
            "name.g2o:2: expected 11 fields after EDGE_SE2, found '10 fields'");
}

TEST(ReadG2o, TooManyFieldsIsRejected) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0 1 7\n"),
            "name.g2o:2: expected 11 fields after EDGE_SE2, found '12 fields'");
}

TEST(ReadG2o, TooFewFieldsOnVertexIsRejected) {
  EXPECT_EQ(ReadError("VERTEX_SE3:QUAT 0 0 0 0 0 0 0\n"),
            "name.g2o:1: expected 8 fields after VERTEX_SE3:QUAT, found '7 fields'");
}

TEST(ReadG2o, NanIsRejected) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 2 1 nan 0 1 0 0 1 0 1\n"),
            "name.g2o:2: expected a finite number for dy, found 'nan'");
}

TEST(ReadG2o, InfIsRejected) {
  EXPECT_EQ(ReadError("\n" + kEdge2 + "\nEDGE_SE2 1 2 1 0 -inf 1 0 0 1 0 1\n"),
            "name.g2o:3: expected a finite number for dtheta, found '-inf'");
}

TEST(ReadG2o, OverflowingNumberIsRejectedAsNotFinite) {
  EXPECT_EQ(ReadError("EDGE_SE2 0 1 1e999 0 0 1 0 0 1 0 1\n"),
            "name.g2o:1: expected a finite number for dx, found '1e999'");
}

TEST(ReadG2o, UnknownTagIsRejectedByDefault) {
  EXPECT_THAT(ReadError(kEdge2 + "\nEDGE_SE2_XY 1 2 3\n"),
              StartsWith("name.g2o:2: expected a g2o tag (VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT, "
                         "EDGE_SE3:QUAT, FIX), found 'EDGE_SE2_XY'"));
}

TEST(ReadG2o, UnknownTagIsSkippedWithWarningWhenAllowed) {
  std::vector<std::string> warnings;
  G2oReadOptions options;
  options.allow_unknown_tags = true;
  options.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
  const PoseGraph graph = Read(kEdge2 + "\nPARAMS_SE3OFFSET 0 0 0 0 0 0 0 1\n", options);
  EXPECT_EQ(graph.num_measurements(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("name.g2o:2:"));
  EXPECT_THAT(warnings[0], HasSubstr("PARAMS_SE3OFFSET"));
}

TEST(ReadG2o, TranslationBlockNotPositiveDefiniteIsRejected) {
  // [[1, 2], [2, 1]] has eigenvalues -1 and 3.
  EXPECT_THAT(ReadError(kEdge2 + "\nEDGE_SE2 1 2 1 0 0 1 2 0 1 0 1\n"),
              StartsWith("name.g2o:2: expected a positive definite translation block of the information matrix, "
                         "found 'eigenvalues"));
}

TEST(ReadG2o, SingularRotationBlockIsRejected) {
  EXPECT_THAT(ReadError("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 0\n"),
              StartsWith("name.g2o:1: expected a positive definite rotation block of the information matrix"));
  // 3D: the rotation block (the last three rows) diag(1, 1, -1).
  EXPECT_THAT(ReadError(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 -1\n"),
              StartsWith("name.g2o:2: expected a positive definite rotation block of the information matrix"));
}

TEST(ReadG2o, DenormalInformationIsRejectedAsANonFiniteWeight) {
  // The 3x3 block passes a Cholesky test, but tau = 3 / tr(inv) = 3 / inf = 0.
  EXPECT_THAT(ReadError("EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1e-320 0 0 0 0 0 1e-320 0 0 0 0 1e-320 0 0 0 1 0 0 1 0 1\n"),
              StartsWith("name.g2o:1: expected an information matrix giving a finite positive tau in [1e-30, 1e+30], "
                         "found 'tau = "));
}

// Regression: in 2D kappa is I33 itself, so a denormal I33 passed the Cholesky test and gave a
// denormal kappa (asapp eval printed "cost: -"). Now the weight range rejects it at its line.
TEST(ReadG2o, Denormal2dInformationIsRejectedWithItsLine) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0 1e-320\n"),
            "name.g2o:2: expected an information matrix giving a finite positive kappa in [1e-30, 1e+30], "
            "found 'kappa = 9.99989e-321'");
  EXPECT_THAT(ReadError("EDGE_SE2 0 1 1 0 0 1e-320 0 0 1e-320 0 1\n"),
              StartsWith("name.g2o:1: expected an information matrix giving a finite positive tau in"));
  // Denormal and tiny rotation blocks in 3D, and a weight beyond the upper limit.
  EXPECT_THAT(ReadError(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1e-320 0 0 1e-320 0 1e-320\n"),
              StartsWith("name.g2o:2: expected an information matrix giving a finite positive kappa in"));
  EXPECT_THAT(ReadError("EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1e-31\n"), StartsWith("name.g2o:1: expected an information"));
  EXPECT_THAT(ReadError("EDGE_SE2 0 1 1 0 0 1e-31 0 0 1e-31 0 1\n"),
              StartsWith("name.g2o:1: expected an information matrix giving a finite positive tau in"));
  // Inside the limits is accepted.
  const PoseGraph g = Read("EDGE_SE2 0 1 1 0 0 2e-30 0 0 2e-30 0 1e30\n");
  EXPECT_EQ(g.measurements()[0].kappa, 1e30);
  EXPECT_NEAR(g.measurements()[0].tau, 2e-30, 1e-44);
}

// Regression: a quaternion component above ~1e154 made q.norm() overflow and an internal check
// abort the process. It is now an ordinary parse error at the line (the magnitude limit), and the
// normalisation of the components that are allowed cannot overflow.
TEST(ReadG2o, HugeQuaternionIsAParseErrorNotAnAbort) {
  EXPECT_EQ(ReadError("VERTEX_SE3:QUAT 0 0 0 0 1e200 0 0 1\n" + kEdge3 + "\n"),
            "name.g2o:1: expected a number of magnitude at most 1e+30 for qx, found '1e200'");
  EXPECT_EQ(ReadError(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 1.7e308 1.7e308 " + kIdentityInfo6 + "\n"),
            "name.g2o:2: expected a number of magnitude at most 1e+30 for qz, found '1.7e308'");
  // The largest allowed components give the right rotation: (0, 0, 1, 1) / sqrt(2), 90 degrees about z.
  const PoseGraph g = Read("EDGE_SE3:QUAT 0 1 1 0 0 0 0 1e30 1e30 " + kIdentityInfo6 + "\n");
  Matrix expected = Matrix::Identity(3, 3);
  expected.topLeftCorner(2, 2) = Rotation2D(std::acos(-1.0) / 2);
  EXPECT_LE((g.measurements()[0].R - expected).norm(), kTolerance);
}

TEST(ReadG2o, NumbersBeyondTheMagnitudeLimitAreRejected) {
  EXPECT_EQ(ReadError("EDGE_SE2 0 1 1e31 0 0 1 0 0 1 0 1\n"),
            "name.g2o:1: expected a number of magnitude at most 1e+30 for dx, found '1e31'");
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 -1e300 0\n" + kEdge2 + "\n"),
            "name.g2o:1: expected a number of magnitude at most 1e+30 for y, found '-1e300'");
  EXPECT_EQ(ReadError("EDGE_SE2 0 1 1 0 0 1 0 0 1 1e100 1\n"),
            "name.g2o:1: expected a number of magnitude at most 1e+30 for an information matrix entry, found '1e100'");
}

bool AllPrintable(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c <= 0x7e; });
}

// Regression: errors echoed raw input bytes, so a file could send terminal escapes or an 8 MB
// field into the message. The quoted text is now printable and at most ~80 characters.
TEST(ReadG2o, ErrorsQuoteShortPrintableText) {
  const std::string escape_tag = "\x1b]0;owned\x07\x1b[2J";
  const std::string e1 = ReadError(kEdge2 + "\n" + escape_tag + " 1 2\n");
  EXPECT_TRUE(AllPrintable(e1)) << e1;
  EXPECT_THAT(e1, HasSubstr("name.g2o:2: expected a g2o tag"));
  EXPECT_THAT(e1, HasSubstr("found '\\x1b]0;owned\\x07\\x1b[2J'"));

  const std::string huge(8 * 1024 * 1024, '9');
  for (const std::string& text : {"EDGE_SE2 0 1 " + huge + " 0 0 1 0 0 1 0 1\n",   // a number
                                  kEdge2 + "\n" + huge + "\n",                      // a tag
                                  "EDGE_SE2 0 " + huge + " 1 0 0 1 0 0 1 0 1\n"}) {  // an id
    const std::string e = ReadError(text);
    EXPECT_TRUE(AllPrintable(e)) << e.substr(0, 300);
    EXPECT_LT(e.size(), 250u) << e.substr(0, 300);
    EXPECT_THAT(e, HasSubstr("... (8388608 bytes)'"));
    EXPECT_THAT(e, StartsWith("name.g2o:"));
  }
  EXPECT_THAT(ReadError("EDGE_SE2 0 1 " + huge + " 0 0 1 0 0 1 0 1\n"),
              StartsWith("name.g2o:1: expected a finite number for dx, found '9999"));

  // Warnings quote the same way.
  std::vector<std::string> warnings;
  G2oReadOptions options;
  options.allow_unknown_tags = true;
  options.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
  Read(kEdge2 + "\n" + escape_tag + huge + "\n", options);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(AllPrintable(warnings[0]));
  EXPECT_LT(warnings[0].size(), 200u);
  EXPECT_THAT(warnings[0], StartsWith("name.g2o:2: warning: skipping unknown tag '\\x1b]0;owned"));
}

// Cross terms between translation and rotation can make the whole matrix indefinite while both
// blocks are positive definite: accepted, the weights come from the blocks, one warning per file
// with the count and the first line.
TEST(ReadG2o, IndefiniteCrossTermsAreAcceptedWithOneWarning) {
  // Translation block 4 I, rotation block 9 I; off-diagonal t-r terms 10 > sqrt(4 * 9).
  const std::string coupled3 = "4 0 0 10 0 0 4 0 0 10 0 4 0 0 10 9 0 0 9 0 9";
  const std::string plain3 = "4 0 0 0 0 0 4 0 0 0 0 4 0 0 0 9 0 0 9 0 9";
  std::vector<std::string> warnings;
  G2oReadOptions options;
  options.warn = [&warnings](const std::string& w) { warnings.push_back(w); };
  const PoseGraph coupled = Read(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 " + coupled3 +
                                     "\nEDGE_SE3:QUAT 2 3 1 0 0 0 0 0 1 " + coupled3 + "\n",
                                 options);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], StartsWith("name.g2o:2: warning: 2 of 3 edges have an information matrix that is not positive definite"));
  const PoseGraph plain = Read(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 " + plain3 +
                               "\nEDGE_SE3:QUAT 2 3 1 0 0 0 0 0 1 " + plain3 + "\n",
                               options);
  EXPECT_EQ(warnings.size(), 1u) << "a positive definite file warns about nothing";
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(coupled.measurements()[e].kappa, plain.measurements()[e].kappa) << "edge " << e;
    EXPECT_EQ(coupled.measurements()[e].tau, plain.measurements()[e].tau) << "edge " << e;
  }
  EXPECT_NEAR(coupled.measurements()[1].tau, 4.0, kTolerance);        // 3 / tr(I / 4)
  EXPECT_NEAR(coupled.measurements()[1].kappa, 4.5, kTolerance);      // 3 / (2 tr(I / 9))
  // 2D: [[1, 0, 3], [0, 1, 0], [3, 0, 1]] is indefinite; tau = 1, kappa = 1.
  warnings.clear();
  const PoseGraph g2 = Read(kEdge2 + "\nEDGE_SE2 1 2 1 0 0 1 0 3 1 0 1\n", options);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], StartsWith("name.g2o:2: warning: 1 of 2 edges"));
  EXPECT_NEAR(g2.measurements()[1].tau, 1.0, kTolerance);
  EXPECT_NEAR(g2.measurements()[1].kappa, 1.0, kTolerance);
}

TEST(ReadG2o, ZeroNormQuaternionIsRejected) {
  EXPECT_EQ(ReadError(kEdge3 + "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 0 " + kIdentityInfo6 + "\n"),
            "name.g2o:2: expected a non-zero quaternion (qx qy qz qw), found '0 0 0 0'");
}

TEST(ReadG2o, ZeroNormVertexQuaternionIsRejected) {
  EXPECT_EQ(ReadError("VERTEX_SE3:QUAT 0 1 2 3 0 0 0 0\n"),
            "name.g2o:1: expected a non-zero quaternion (qx qy qz qw), found '0 0 0 0'");
}

TEST(ReadG2o, SelfLoopIsRejected) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 1 1 0 0 1 0 0 1 0 1\n"),
            "name.g2o:2: expected an edge between two different vertices, found '1 1'");
}

TEST(ReadG2o, MixedDimensionsAreRejected) {
  EXPECT_EQ(ReadError("# 2D first\n" + kEdge2 + "\n" + kEdge3 + "\n"),
            "name.g2o:3: expected a 2D tag (the file is 2D since line 2), found 'EDGE_SE3:QUAT'");
}

TEST(ReadG2o, MixedVertexDimensionIsRejected) {
  EXPECT_EQ(ReadError(kEdge3 + "\nVERTEX_SE2 0 0 0 0\n"),
            "name.g2o:2: expected a 3D tag (the file is 3D since line 1), found 'VERTEX_SE2'");
}

TEST(ReadG2o, EdgeToUndeclaredVertexIsRejectedWhenVerticesArePresent) {
  const std::string text =
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n" + kEdge2 + "\nEDGE_SE2 1 5 1 0 0 1 0 0 1 0 1\n";
  EXPECT_EQ(ReadError(text),
            "name.g2o:4: expected an edge between declared vertices (VERTEX lines are present), found '5'");
}

TEST(ReadG2o, DuplicateVertexIdIsRejected) {
  EXPECT_EQ(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n\nVERTEX_SE2 1 2 0 0\n" + kEdge2 + "\n"),
            "name.g2o:4: expected a vertex id not declared before (first declared at line 2), found '1'");
}

TEST(ReadG2o, DisconnectedGraphIsRejectedAtFirstUnreachableVertex) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\nEDGE_SE2 1 0 1 0 0 1 0 0 1 0 1\n"),
            "name.g2o:2: expected a connected pose graph (2 components; vertex 0 cannot reach this one), "
            "found 'vertex 2'");
}

TEST(ReadG2o, IsolatedDeclaredVertexMakesGraphDisconnected) {
  EXPECT_THAT(ReadError("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 7 1 0 0\n" + kEdge2 + "\n"),
              StartsWith("name.g2o:3: expected a connected pose graph (2 components"));
}

TEST(ReadG2o, DisconnectedGraphIsAcceptedWhenNotRequired) {
  G2oReadOptions options;
  options.require_connected = false;
  const PoseGraph graph = Read(kEdge2 + "\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n", options);
  EXPECT_EQ(graph.NumConnectedComponents(), 2u);
}

TEST(ReadG2o, NegativeIdIsRejected) {
  EXPECT_EQ(ReadError(kEdge2 + "\nEDGE_SE2 1 -2 1 0 0 1 0 0 1 0 1\n"),
            "name.g2o:2: expected a non-negative integer vertex id for the second vertex, found '-2'");
}

TEST(ReadG2o, NegativeVertexIdIsRejected) {
  EXPECT_EQ(ReadError("VERTEX_SE2 -1 0 0 0\n"),
            "name.g2o:1: expected a non-negative integer vertex id for the vertex, found '-1'");
}

TEST(ReadG2o, FractionalIdIsRejected) {
  EXPECT_EQ(ReadError("EDGE_SE2 0.5 1 1 0 0 1 0 0 1 0 1\n"),
            "name.g2o:1: expected a non-negative integer vertex id for the first vertex, found '0.5'");
}

TEST(ReadG2o, IdBeyondSixtyFourBitsIsRejected) {
  EXPECT_THAT(ReadError("EDGE_SE2 0 18446744073709551616 1 0 0 1 0 0 1 0 1\n"),
              StartsWith("name.g2o:1: expected a non-negative integer vertex id for the second vertex"));
}

// --- Accepted input ----------------------------------------------------------------------------

TEST(ReadG2o, BlankLinesAndCommentsAreSkippedWithoutRepeatingEdges) {
  const std::string text = "# header\n" + kEdge2 + "\n\n\n   # indented comment\n\t\nEDGE_SE2 1 2 2 0 0 1 0 0 1 0 1\n\n";
  const PoseGraph graph = Read(text);
  ASSERT_EQ(graph.num_measurements(), 2u);
  EXPECT_EQ(graph.num_poses(), 3u);
  EXPECT_EQ(graph.measurements()[0].line, 2u);
  EXPECT_EQ(graph.measurements()[1].line, 7u);
  EXPECT_NEAR(graph.measurements()[1].t(0), 2.0, kTolerance);
}

TEST(ReadG2o, WindowsLineEndingsAreAccepted) {
  const PoseGraph graph = Read(kEdge2 + "\r\nEDGE_SE2 1 2 2 0 0 1 0 0 1 0 1\r\n");
  EXPECT_EQ(graph.num_measurements(), 2u);
}

TEST(ReadG2o, DuplicateEdgeLinesAreKeptAsTwoMeasurements) {
  const PoseGraph graph = Read(kEdge2 + "\n" + kEdge2 + "\n");
  ASSERT_EQ(graph.num_measurements(), 2u);
  EXPECT_EQ(graph.num_poses(), 2u);
  for (const RelativeMeasurement& m : graph.measurements()) {
    EXPECT_EQ(m.i, 0u);
    EXPECT_EQ(m.j, 1u);
  }
}

TEST(ReadG2o, SparseIdsAreRemappedInAscendingOrder) {
  const PoseGraph graph = Read(
      "EDGE_SE2 35 10 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 10 20 1 0 0 1 0 0 1 0 1\n");
  ASSERT_EQ(graph.num_poses(), 3u);
  EXPECT_EQ(graph.ids(), (std::vector<std::uint64_t>{10, 20, 35}));
  EXPECT_EQ(graph.IndexOf(10), 0);
  EXPECT_EQ(graph.IndexOf(20), 1);
  EXPECT_EQ(graph.IndexOf(35), 2);
  EXPECT_EQ(graph.IndexOf(11), -1);
  ASSERT_EQ(graph.num_measurements(), 2u);
  EXPECT_EQ(graph.measurements()[0].i, 2u);
  EXPECT_EQ(graph.measurements()[0].j, 0u);
  EXPECT_EQ(graph.measurements()[1].i, 0u);
  EXPECT_EQ(graph.measurements()[1].j, 1u);
}

TEST(ReadG2o, NonUnitQuaternionGivesExactRotation) {
  // (qx, qy, qz, qw) = 3 * (0.1, -0.2, 0.3, 0.9) / |.|: length 3 * 0.9899... != 1.
  const std::string text = "EDGE_SE3:QUAT 0 1 1 2 3 0.3 -0.6 0.9 2.7 " + kIdentityInfo6 + "\n";
  const PoseGraph graph = Read(text);
  const Matrix& R = graph.measurements().at(0).R;
  ASSERT_EQ(R.rows(), 3);
  EXPECT_LE((R.transpose() * R - Matrix::Identity(3, 3)).norm(), kTolerance);
  EXPECT_NEAR(R.determinant(), 1.0, kTolerance);
  const Matrix expected = Eigen::Quaterniond(0.9, 0.1, -0.2, 0.3).normalized().toRotationMatrix();
  EXPECT_LE((R - expected).norm(), kTolerance);
}

TEST(ReadG2o, WeightsFromNonIsotropicInformation2D) {
  // I = [[I11 I12 I13], [. I22 I23], [. . I33]].
  const double I11 = 4.0, I12 = 1.0, I13 = 0.5, I22 = 9.0, I23 = -0.25, I33 = 7.0;
  std::ostringstream line;
  line.precision(17);
  line << "EDGE_SE2 0 1 1 0 0 " << I11 << ' ' << I12 << ' ' << I13 << ' ' << I22 << ' ' << I23 << ' ' << I33
       << '\n';
  const PoseGraph graph = Read(line.str());
  const RelativeMeasurement& m = graph.measurements().at(0);
  // kappa = I33; tau = 2 / tr(inv([[I11 I12] [I12 I22]])), tr(inv) = (I11 + I22) / det.
  const double expected_kappa = I33;
  const double expected_tau = 2.0 / ((I11 + I22) / (I11 * I22 - I12 * I12));
  asapp::testing::ExpectRelativeClose(m.kappa, expected_kappa, kTolerance, "kappa");
  asapp::testing::ExpectRelativeClose(m.tau, expected_tau, kTolerance, "tau");
  EXPECT_NEAR(expected_tau, 70.0 / 13.0, kTolerance);
}

// Trace of the inverse of a symmetric 3 x 3 matrix: (sum of principal 2 x 2 minors) / det.
double TraceOfInverse3(const double A[3][3]) {
  const double minors = (A[1][1] * A[2][2] - A[1][2] * A[2][1]) + (A[0][0] * A[2][2] - A[0][2] * A[2][0]) +
                        (A[0][0] * A[1][1] - A[0][1] * A[1][0]);
  const double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                     A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
  return minors / det;
}

TEST(ReadG2o, WeightsFromNonIsotropicInformation3D) {
  // Translation block first, rotation block second, small cross terms.
  const double Ot[3][3] = {{4.0, 1.0, 0.0}, {1.0, 5.0, 0.5}, {0.0, 0.5, 6.0}};
  const double Or[3][3] = {{10.0, 2.0, 1.0}, {2.0, 20.0, 3.0}, {1.0, 3.0, 30.0}};
  const double cross = 0.1;  // every entry of the off-diagonal 3 x 3 block
  double full[6][6];
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) {
      if (r < 3 && c < 3) full[r][c] = Ot[r][c];
      else if (r >= 3 && c >= 3) full[r][c] = Or[r - 3][c - 3];
      else full[r][c] = cross;
    }
  std::ostringstream line;
  line.precision(17);
  line << "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1";
  for (int r = 0; r < 6; ++r)
    for (int c = r; c < 6; ++c) line << ' ' << full[r][c];
  line << '\n';
  const PoseGraph graph = Read(line.str());
  const RelativeMeasurement& m = graph.measurements().at(0);
  const double expected_tau = 3.0 / TraceOfInverse3(Ot);
  const double expected_kappa = 3.0 / (2.0 * TraceOfInverse3(Or));
  asapp::testing::ExpectRelativeClose(m.tau, expected_tau, kTolerance, "tau");
  asapp::testing::ExpectRelativeClose(m.kappa, expected_kappa, kTolerance, "kappa");
  EXPECT_NE(m.tau, m.kappa);
}

TEST(ReadG2o, VertexLinesBecomeTheInitialEstimate2D) {
  const PoseGraph graph = Read("VERTEX_SE2 4 1.5 -2 0.25\nVERTEX_SE2 2 0 0 0\nEDGE_SE2 2 4 1 0 0 1 0 0 1 0 1\n");
  ASSERT_TRUE(graph.has_initial_estimate());
  ASSERT_EQ(graph.initial_estimate().size(), 2u);
  const Pose& p = graph.initial_estimate()[1];  // id 4 is index 1
  EXPECT_NEAR(p.t(0), 1.5, kTolerance);
  EXPECT_NEAR(p.t(1), -2.0, kTolerance);
  EXPECT_LE((p.R - Rotation2D(0.25)).norm(), kTolerance);
  EXPECT_LE((graph.initial_estimate()[0].R - Matrix::Identity(2, 2)).norm(), kTolerance);
}

TEST(ReadG2o, VertexLinesBecomeTheInitialEstimate3D) {
  const PoseGraph graph = Read("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 2 3 0 0 2 2\n" + kEdge3 + "\n");
  ASSERT_EQ(graph.initial_estimate().size(), 2u);
  const Pose& p = graph.initial_estimate()[1];
  EXPECT_LE((p.t - Eigen::Vector3d(1, 2, 3)).norm(), kTolerance);
  const Matrix expected = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LE((p.R - expected).norm(), kTolerance);
}

TEST(ReadG2o, NoVertexLinesMeansNoInitialEstimate) {
  EXPECT_FALSE(Read(kEdge2 + "\n").has_initial_estimate());
}

TEST(ReadG2o, FixLinesAreAccepted) {
  const PoseGraph graph = Read("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nFIX 0\n" + kEdge2 + "\n");
  EXPECT_EQ(graph.num_poses(), 2u);
  EXPECT_EQ(graph.num_measurements(), 1u);
}

TEST(ReadG2o, SymbolKeysAreRecognised) {
  const std::uint64_t a0 = MakeSymbolKey('a', 0), a1 = MakeSymbolKey('a', 1), b0 = MakeSymbolKey('b', 0);
  std::ostringstream text;
  text << "EDGE_SE2 " << a0 << ' ' << a1 << " 1 0 0 1 0 0 1 0 1\n"
       << "EDGE_SE2 " << a1 << ' ' << b0 << " 1 0 0 1 0 0 1 0 1\n";
  const PoseGraph graph = Read(text.str());
  EXPECT_TRUE(graph.HasSymbolKeys());
  EXPECT_EQ(graph.ids(), (std::vector<std::uint64_t>{a0, a1, b0}));
  EXPECT_FALSE(Read(kEdge2 + "\n").HasSymbolKeys());
}

TEST(ReadG2o, UndeclaredSymbolKeyIsPrintedAsLetterAndIndex) {
  std::ostringstream text;
  text << "VERTEX_SE2 " << MakeSymbolKey('a', 0) << " 0 0 0\n"
       << "EDGE_SE2 " << MakeSymbolKey('a', 0) << ' ' << MakeSymbolKey('c', 17) << " 1 0 0 1 0 0 1 0 1\n";
  EXPECT_THAT(ReadError(text.str()), StartsWith("name.g2o:2: expected an edge between declared vertices"));
  EXPECT_THAT(ReadError(text.str()), HasSubstr("found 'c17'"));
}

TEST(ReadG2o, RepositoryGraphsParse) {
  const PoseGraph g2 = ReadG2o(asapp::testing::DataPath("tiny_2d.g2o"));
  EXPECT_EQ(g2.dim(), 2);
  EXPECT_EQ(g2.num_poses(), 12u);
  EXPECT_EQ(g2.num_measurements(), 14u);
  const PoseGraph g3 = ReadG2o(asapp::testing::DataPath("tiny_3d.g2o"));
  EXPECT_EQ(g3.dim(), 3);
  EXPECT_EQ(g3.num_poses(), 10u);
  EXPECT_EQ(g3.num_measurements(), 14u);
}

}  // namespace
}  // namespace asapp
