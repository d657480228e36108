#include "asapp/common/errors.h"

#include "asapp/common/check.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace asapp {
namespace {

std::string FormatParseError(const std::string& path, std::size_t line, const std::string& expected,
                             const std::string& found) {
  std::string where = path;
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": expected " + expected + ", found '" + found + "'";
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
