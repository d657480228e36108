/// \file
/// Exceptions for bad input (files, flags, peer messages).
///
/// Bad input is reported by throwing one of these; programmer errors use ASAPP_CHECK (check.h) and
/// numerical failures are returned in a Summary. what() of a ParseError reads
/// `path:line: expected X, found 'Y'`, the form every asapp tool prints.
#ifndef ASAPP_COMMON_ERRORS_H_
#define ASAPP_COMMON_ERRORS_H_

#include <cstddef>
#include <stdexcept>
#include <string>

namespace asapp {

/// Any input the user gave that asapp cannot accept (flags, values, files). Exit code 2 in apps.
class InvalidInput : public std::runtime_error {
 public:
  explicit InvalidInput(const std::string& message) : std::runtime_error(message) {}
};

/// A file that does not parse, with its position. line == 0 means "the file as a whole".
class ParseError : public InvalidInput {
 public:
  /// Builds `path:line: expected <expected>, found '<found>'`. `found` (input text) is quoted
  /// with QuoteInput (quote.h): printable, at most ~80 characters; the path has its non-printable
  /// bytes escaped. `expected` is the program's own text and is used as given.
  ParseError(const std::string& path, std::size_t line, const std::string& expected,
             const std::string& found);

  const std::string& path() const { return path_; }  ///< File name as given by the caller.
  std::size_t line() const { return line_; }         ///< 1-based line, 0 if not tied to a line.

 private:
  std::string path_;
  std::size_t line_;
};

}  // namespace asapp

#endif  // ASAPP_COMMON_ERRORS_H_
