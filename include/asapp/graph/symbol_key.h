/// \file
/// GTSAM-style symbol keys: a 64-bit vertex id whose top 8 bits hold a character (the robot
/// letter, 'a'..'z' or 'A'..'Z') and whose lower 56 bits hold the pose index.
#ifndef ASAPP_GRAPH_SYMBOL_KEY_H_
#define ASAPP_GRAPH_SYMBOL_KEY_H_

#include <cstdint>
#include <string>

namespace asapp {

constexpr int kSymbolIndexBits = 56;                                       ///< Bits of the index.
constexpr std::uint64_t kSymbolIndexMask = (std::uint64_t{1} << kSymbolIndexBits) - 1;

/// The key of pose `index` of robot `letter`.
inline std::uint64_t MakeSymbolKey(char letter, std::uint64_t index) {
  return (static_cast<std::uint64_t>(static_cast<unsigned char>(letter)) << kSymbolIndexBits) |
         (index & kSymbolIndexMask);
}
/// The character in the top 8 bits.
inline char SymbolLetter(std::uint64_t key) { return static_cast<char>(key >> kSymbolIndexBits); }
/// The index in the low 56 bits.
inline std::uint64_t SymbolIndex(std::uint64_t key) { return key & kSymbolIndexMask; }
/// True when the top byte is an ASCII letter (a symbol key, not a plain small id).
inline bool IsSymbolKey(std::uint64_t key) {
  const char c = SymbolLetter(key);
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}
/// "a17" style rendering for messages; plain ids print as numbers.
inline std::string KeyToString(std::uint64_t key) {
  if (!IsSymbolKey(key)) return std::to_string(key);
  return std::string(1, SymbolLetter(key)) + std::to_string(SymbolIndex(key));
}

}  // namespace asapp

#endif  // ASAPP_GRAPH_SYMBOL_KEY_H_
