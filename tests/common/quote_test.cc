// QuoteInput (quote.h): input text inside messages is printable ASCII and short.
#include "asapp/common/quote.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "asapp/common/errors.h"

namespace asapp {
namespace {

bool AllPrintable(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c <= 0x7e; });
}

TEST(QuoteInput, PrintableTextIsKept) {
  EXPECT_EQ(QuoteInput("EDGE_SE2 1.5e3 -0 nan"), "EDGE_SE2 1.5e3 -0 nan");
  EXPECT_EQ(QuoteInput(""), "");
}

TEST(QuoteInput, ControlAndHighBytesAreEscaped) {
  EXPECT_EQ(QuoteInput("\x1b[2Jx"), "\\x1b[2Jx");
  EXPECT_EQ(QuoteInput(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(QuoteInput("\t\r\n\x7f\xff"), "\\x09\\x0d\\x0a\\x7f\\xff");
  EXPECT_EQ(QuoteInput("a\\b"), "a\\\\b");  // a backslash is doubled, so \xNN is unambiguous
}

TEST(QuoteInput, LongTextIsCutWithItsLength) {
  const std::string field(8 * 1024 * 1024, '7');
  const std::string q = QuoteInput(field);
  EXPECT_EQ(q, std::string(kMaxQuotedChars, '7') + "... (8388608 bytes)");
  // Exactly at the limit nothing is cut.
  EXPECT_EQ(QuoteInput(std::string(kMaxQuotedChars, 'x')), std::string(kMaxQuotedChars, 'x'));
  EXPECT_EQ(QuoteInput(std::string(kMaxQuotedChars + 1, 'x')),
            std::string(kMaxQuotedChars, 'x') + "... (81 bytes)");
}

TEST(QuoteInput, EscapesAreNeverSplitAtTheCut) {
  // 79 letters then an escape: the 4-character \x1b would end past 80, so it is left out whole.
  const std::string q = QuoteInput(std::string(79, 'a') + "\x1b" + "tail");
  EXPECT_EQ(q, std::string(79, 'a') + "... (84 bytes)");
  const std::string many_escapes = QuoteInput(std::string(1000, '\x01'));
  EXPECT_EQ(many_escapes.rfind("... (1000 bytes)"), many_escapes.size() - 16);
  EXPECT_LE(many_escapes.size(), kMaxQuotedChars + 16);
  EXPECT_TRUE(AllPrintable(many_escapes));
}

TEST(QuoteInput, ParseErrorQuotesTheFoundTextAndThePath) {
  const ParseError e("dir/\x1b]0;title\x07.g2o", 3, "a number for dx", "\x1b[31m" + std::string(100000, '9'));
  const std::string what = e.what();
  EXPECT_TRUE(AllPrintable(what)) << what;
  EXPECT_EQ(what.rfind("dir/\\x1b]0;title\\x07.g2o:3: expected a number for dx, found '\\x1b[31m", 0), 0u) << what;
  EXPECT_LT(what.size(), 200u);
  EXPECT_NE(what.find("... (100005 bytes)'"), std::string::npos) << what;
  EXPECT_EQ(e.path(), "dir/\x1b]0;title\x07.g2o");  // the accessor keeps the caller's path
}

}  // namespace
}  // namespace asapp
