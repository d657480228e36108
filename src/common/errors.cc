#include "asapp/common/errors.h"

#include "asapp/common/check.h"
#include "asapp/common/quote.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace asapp {
namespace {

constexpr std::size_t kMaxQuotedPathChars = 1024;

std::string FormatParseError(const std::string& path, std::size_t line, const std::string& expected,
                             const std::string& found) {
  // The path is quoted with a generous bound (it names the file, cutting it would hide which);
  // the found text is a field or line of the input and gets the usual short bound.
  std::string where = QuoteInput(path, kMaxQuotedPathChars);
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": expected " + expected + ", found '" + QuoteInput(found) + "'";
}

}  // namespace

ParseError::ParseError(const std::string& path, std::size_t line, const std::string& expected,
                       const std::string& found)
    : InvalidInput(FormatParseError(path, line, expected, found)), path_(path), line_(line) {}

namespace internal {

CheckFailure::CheckFailure(const char* file, int line, const char* condition) {
  stream_ << file << ":" << line << ": check failed: " << condition << ": ";
}

CheckFailure::~CheckFailure() {
  std::cerr << stream_.str() << std::endl;
  std::abort();
}

}  // namespace internal
}  // namespace asapp
