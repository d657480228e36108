#include "asapp/common/check.h"
#include "asapp/common/errors.h"

#include <gtest/gtest.h>

namespace asapp {
namespace {

TEST(ParseError, FormatsPathLineExpectedFound) {
  const ParseError e("graph.g2o", 12, "a number for dx", "abc");
  EXPECT_STREQ(e.what(), "graph.g2o:12: expected a number for dx, found 'abc'");
  EXPECT_EQ(e.line(), 12u);
  EXPECT_EQ(e.path(), "graph.g2o");
}

TEST(ParseError, LineZeroOmitsTheLine) {
  const ParseError e("graph.g2o", 0, "a readable g2o file", "cannot open");
  EXPECT_STREQ(e.what(), "graph.g2o: expected a readable g2o file, found 'cannot open'");
}

TEST(CheckDeathTest, FailedCheckPrintsFileLineAndMessage) {
  EXPECT_DEATH({ ASAPP_CHECK(1 + 1 == 3) << "arithmetic is " << "broken"; }, "check_test.cc:[0-9]+: check failed: 1 \\+ 1 == 3: arithmetic is broken");
}

TEST(Check, PassingCheckDoesNothing) {
  int evaluated = 0;
  ASAPP_CHECK(++evaluated == 1) << "never printed";
  EXPECT_EQ(evaluated, 1);
}

}  // namespace
}  // namespace asapp
