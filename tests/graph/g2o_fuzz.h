// The g2o fuzz loop's parts: seed texts, a seeded mutator, and the checks that one input must
// pass on its way through the reader and the steps a user's run takes after it (weights, the cost
// and gradient that `asapp eval` prints, the estimate reader, the chordal start of `asapp solve`).
#ifndef ASAPP_TESTS_GRAPH_G2O_FUZZ_H_
#define ASAPP_TESTS_GRAPH_G2O_FUZZ_H_

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace asapp::fuzz {

/// Name the fuzz inputs are read under; every rejection must start with "<kInputName>:<line>: ".
constexpr const char* kInputName = "fuzz.g2o";
/// Longest error message the loop accepts (the quoted field is ~80 characters of it).
constexpr std::size_t kMaxMessageLength = 400;

/// Small valid g2o texts, 2D and 3D, with and without VERTEX lines, to mutate.
std::vector<std::string> SeedTexts();

/// One to four random mutations of `text`: byte flips, control bytes, tokens replaced by extreme
/// or malformed numbers and long tokens, truncation, lines duplicated, removed or swapped, a very
/// long line, tokens swapped for other tags.
std::string Mutate(const std::string& text, std::mt19937_64& rng);

/// What happened to one input.
struct Outcome {
  bool accepted = false;  ///< The reader built a graph.
  bool chordal_ok = false;  ///< Accepted and the chordal start gave finite poses.
  std::string failure;    ///< Empty when every check passed, else what went wrong.
};

/// Reads `text` as a g2o graph and, when it is accepted, runs the downstream steps; checks that a
/// rejection is a ParseError of the documented form and that an accepted graph gives finite weights,
/// cost and gradient. Must not crash or hang (the test's watchdog and signal handler see to that).
/// `allow_unknown_tags` is the reader option of `asapp eval --allow-unknown-tags`.
Outcome CheckInput(const std::string& text, bool allow_unknown_tags);

/// The generator of input `index` of a run with `seed` (so one input can be replayed alone).
std::mt19937_64 InputRng(std::uint64_t seed, std::uint64_t index);

}  // namespace asapp::fuzz

#endif  // ASAPP_TESTS_GRAPH_G2O_FUZZ_H_
