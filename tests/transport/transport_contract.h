// The transport contract: one suite of checks that every Transport backend must pass
// (transport/transport.h; docs/DESIGN.md "Layers"). The checks are written once, in
// transport_contract.cc, as per-robot parts of phases on the robot line 0 - 1 - 2, so they run
// unchanged whether one process holds all three endpoints (in-process, LCM over memq://) or each
// MPI rank holds its own (tests/mpi/transport_contract_test.cc).
//
// What every backend promises:
//  1. Separators reach the sender's neighbours only: 0 and 2 get 1's, 1 gets 0's and 2's, 2 never
//     gets 0's (nor 0 gets 2's).
//  2. A status record reaches every other robot, never the sender itself.
//  3. Per sender and message kind, a receiver never sees an older publication after a newer
//     one: delivered sequences (and the payload tags the test puts in `iteration`) strictly
//     increase, so nothing is duplicated either; the last publication eventually arrives while
//     the robots keep polling. Newest-wins backends (MPI windows, LCM) may drop the ones between.
//  4. The payload arrives intact (robot, poses, values, d, r, phase, aligned, tree depth,
//     iteration, edge weights; status gradnorm, flags and GNC fields), as a copy: the sender may
//     reuse its buffer at once.
//     The send time is on the receiver's clock and never ahead of it.
//  5. Now() is monotonic and counts seconds.
//  6. Poll never blocks: a poll with nothing pending returns at once (median well under 50 ms).
// What only some backends promise (Promises below) is checked where it is promised: every
// message in publication order across kinds, sequence numbers and stamps passed through
// untouched, an added latency that holds messages back.
//
// Transport.h allows transports in general to reorder, duplicate and lose messages (the fault
// injection wrappers do); the three backends here promise more, and that is what is checked.
#ifndef ASAPP_TESTS_TRANSPORT_TRANSPORT_CONTRACT_H_
#define ASAPP_TESTS_TRANSPORT_TRANSPORT_CONTRACT_H_

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "asapp/transport/transport.h"

namespace asapp::contract {

/// Robot 0 - 1 - 2 in a line: neighbours of each robot (0 and 2 are not neighbours).
const std::vector<std::vector<int>>& Line();
constexpr int kRobots = 3;
/// Dimensions of every separator message of the checks (endpoints are built for them).
constexpr int kD = 2;
constexpr int kR = 3;
/// The most poses one separator message of the checks holds.
constexpr std::size_t kMaxPoses = 4;
/// The most edge weights one separator message of the checks holds.
constexpr std::size_t kMaxEdgeWeights = 3;

/// What a backend promises beyond the common contract.
struct Promises {
  /// Every publication is delivered, in publication order across both kinds (no newest-wins).
  bool every_message = false;
  /// The delivered `sequence` is the published one (LCM renumbers per receiver instead).
  bool sequence_intact = false;
  /// `send_time` and `global_stamp` pass through untouched (LCM stamps its own send time).
  bool stamps_intact = false;
  /// Endpoints can be built with an added latency that holds every message back.
  bool latency = false;
};

struct TeamOptions {
  double latency = 0.0;  ///< Added latency, seconds (only where Promises::latency).
};

/// One robot's part in a phase, called once with the robot's own endpoint.
using Play = std::function<void(int robot, Transport& endpoint)>;
/// The robots that play `play` in a phase.
struct Part {
  std::vector<int> robots;
  Play play;
};

/// The team under test, seen from one process: the endpoints of the robots it runs.
class Team {
 public:
  virtual ~Team() = default;
  /// Every robot of every part that this process runs plays its part (one process: in the
  /// listed order, or concurrently where the backend is thread-safe; MPI: each rank its own,
  /// all ranks at once). Returns when every robot of the team has finished the phase.
  virtual void Phase(const std::vector<Part>& parts) = 0;
};

/// A backend: what it promises and how to build a team on it (collective under MPI).
struct Backend {
  std::string name;
  Promises promises;
  std::function<std::unique_ptr<Team>(const TeamOptions&)> make;
  /// Non-empty: why the backend cannot run here (the checks are skipped).
  std::function<std::string()> unavailable;
};
inline void PrintTo(const Backend& b, std::ostream* os) { *os << b.name; }

/// Collects what Poll hands over, with the endpoint's clock after the poll that delivered it.
class Inbox : public MessageHandler {
 public:
  void OnSeparators(const SeparatorMessage& m) override;
  void OnStatus(const StatusMessage& s) override;
  /// One Poll; stamps what it delivered with t.Now() taken after it.
  void PollOnce(Transport& t);
  std::size_t size() const { return separators.size() + statuses.size(); }

  std::vector<SeparatorMessage> separators;
  std::vector<double> separators_at;
  std::vector<StatusMessage> statuses;
  std::vector<double> statuses_at;
  std::string order;  ///< 's' / 't' per delivered separator / status message
};

/// The checks; tests instantiate the suite TransportContract with their backends:
///   INSTANTIATE_TEST_SUITE_P(Backends, TransportContract, ::testing::Values(...), BackendName);
/// Under MPI a check must not leave between phases (the other ranks would wait in the barrier),
/// so assertions that return early live inside parts only.
class TransportContract : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override;
  std::unique_ptr<Team> Make(const TeamOptions& options = {}) const { return GetParam().make(options); }
  const Promises& promises() const { return GetParam().promises; }
};

std::string BackendName(const ::testing::TestParamInfo<Backend>& info);

}  // namespace asapp::contract

#endif  // ASAPP_TESTS_TRANSPORT_TRANSPORT_CONTRACT_H_
