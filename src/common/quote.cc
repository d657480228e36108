#include "asapp/common/quote.h"

#include <algorithm>

namespace asapp {

std::string QuoteInput(std::string_view text, std::size_t max_chars) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(std::min(text.size(), max_chars) + 24);
  for (std::size_t k = 0; k < text.size(); ++k) {
    const unsigned char c = static_cast<unsigned char>(text[k]);
    char piece[4];
    std::size_t len = 0;
    if (c == '\\') {
      piece[len++] = '\\';
      piece[len++] = '\\';
    } else if (c >= 0x20 && c <= 0x7e) {
      piece[len++] = static_cast<char>(c);
    } else {
      piece[len++] = '\\';
      piece[len++] = 'x';
      piece[len++] = kHex[c >> 4];
      piece[len++] = kHex[c & 0xf];
    }
    if (out.size() + len > max_chars) {
      out += "... (" + std::to_string(text.size()) + " bytes)";
      return out;
    }
    out.append(piece, len);
  }
  return out;
}

}  // namespace asapp
