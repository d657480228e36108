// Small transport messages for the transport tests: recognisable by sender and sequence.
#ifndef ASAPP_TESTS_TESTING_TEST_MESSAGES_H_
#define ASAPP_TESTS_TESTING_TEST_MESSAGES_H_

#include <cstdint>

#include "asapp/transport/messages.h"

namespace asapp::testing {

/// Two 2D separator poses of rank 3 from `robot` (vertex ids 10 robot, 10 robot + 1), every value
/// equal to `sequence`.
inline SeparatorMessage Separators(int robot, std::uint64_t sequence) {
  SeparatorMessage m;
  m.robot = robot;
  m.sequence = sequence;
  m.d = 2;
  m.r = 3;
  m.poses = {static_cast<std::uint64_t>(10 * robot), static_cast<std::uint64_t>(10 * robot + 1)};
  m.values = Matrix::Constant(3, 6, static_cast<double>(sequence));
  return m;
}

/// A status of `robot` with gradnorm sequence / 2.
inline StatusMessage Status(int robot, std::uint64_t sequence) {
  StatusMessage s;
  s.robot = robot;
  s.sequence = sequence;
  s.gradnorm = 0.5 * static_cast<double>(sequence);
  return s;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_TESTING_TEST_MESSAGES_H_
