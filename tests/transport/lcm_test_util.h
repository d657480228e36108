// Helpers shared by the LCM tests: an inbox of what Poll hands over, the wire bytes of a
// generated message, and the 3-robot graph of the multi-process tests with its certified f*.
#ifndef ASAPP_TESTS_TRANSPORT_LCM_TEST_UTIL_H_
#define ASAPP_TESTS_TRANSPORT_LCM_TEST_UTIL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "asapp/graph/g2o_io.h"
#include "asapp/solver/certifying_solver.h"
#include "asapp/transport/transport.h"
#include "testing/test_util.h"

namespace asapp::testing {

/// Collects what Poll hands over.
struct Inbox : MessageHandler {
  std::vector<SeparatorMessage> separators;
  std::vector<StatusMessage> statuses;
  void OnSeparators(const SeparatorMessage& m) override { separators.push_back(m); }
  void OnStatus(const StatusMessage& m) override { statuses.push_back(m); }
};

/// The encoded bytes of a generated LCM message.
template <typename T>
std::vector<std::uint8_t> Encode(const T& msg) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}

/// data/sim3_small/graph.g2o (3 robots) and its certified optimum.
inline const std::string& Sim3Graph() {
  static const std::string path = DataPath("sim3_small/graph.g2o");
  return path;
}
inline double Sim3FStar() {
  static const double f = SolveCertified(ReadG2o(Sim3Graph()), CertifyOptions{}).f_star;
  return f;
}

}  // namespace asapp::testing

#endif  // ASAPP_TESTS_TRANSPORT_LCM_TEST_UTIL_H_
