/// \file
/// QuoteInput: the safe form of input text inside an error or warning message.
///
/// Messages about bad input quote the offending field or line. The text comes from a file or a
/// flag, so it may hold terminal escapes, other control bytes or megabytes of one token; echoing
/// it raw would let a file rewrite the user's terminal or flood the log. QuoteInput keeps
/// printable ASCII, writes every other byte as \xNN, and cuts the result after `max_chars`
/// characters with a marker that gives the full length in bytes.
#ifndef ASAPP_COMMON_QUOTE_H_
#define ASAPP_COMMON_QUOTE_H_

#include <cstddef>
#include <string>
#include <string_view>

namespace asapp {

/// Most characters of input text that a message quotes (before the truncation marker).
constexpr std::size_t kMaxQuotedChars = 80;

/// `text` with bytes outside printable ASCII (0x20..0x7e) written as \xNN and a backslash as \\,
/// at most `max_chars` characters long; when cut, "... (N bytes)" follows, N the length of `text`.
/// An escape sequence is never split. The result is printable ASCII only.
std::string QuoteInput(std::string_view text, std::size_t max_chars = kMaxQuotedChars);

}  // namespace asapp

#endif  // ASAPP_COMMON_QUOTE_H_
