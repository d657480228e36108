/// \file
/// LcmCertificateLink: the team's rounds (--refine, engine/process_refine.h) and verification
/// (solver/robot_certificate.h) over LCM, on its own
/// LCM instance and channel `<team>/verify` (type verify_t), with the team key's tags when the
/// team has one. Every robot runs the same operations in the same order, numbered `op`:
///   Exchange  each robot publishes its separator columns (by vertex id) once; a robot waits for
///             the blocks of its neighbours for this op and takes the poses it reads
///   Sum/Max   each robot publishes its share; robot 0 waits for all of them, adds them in robot
///             order (every robot then holds robot 0's numbers, bit for bit) and publishes the result
/// UDP loses datagrams: while it waits, a robot re-sends what it published for its last
/// kResentOps ops, first after `resend_period` and then at doubling intervals up to
/// `max_resend_period` (a peer that is only busy computing is not flooded; a robot can be two
/// ops ahead of a robot that is not its
/// neighbour: an exchange that does not involve it, then a sum that waits for it), and after the
/// last op it lingers, answering, for `linger` seconds. Every wait is
/// bounded by `timeout`: then the call throws std::runtime_error and the verification ends
/// unconverged with the reason (the rounds hand over to the asynchronous loop). A matrix travels
/// as its runs of nonzero entries only (Segments; the receiver starts from zeros). Received datagrams pass the tag, the wire layout check, then
/// validation (sender, kind, sizes, finite values, op within one of ours, one boot per sender).
/// Internal to the engine (not installed).
#ifndef ASAPP_ENGINE_LCM_CERTIFICATE_LINK_H_
#define ASAPP_ENGINE_LCM_CERTIFICATE_LINK_H_

#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "asapp/graph/partition.h"
#include "asapp/graph/pose_graph.h"
#include "asapp/solver/robot_certificate.h"

namespace lcm {
class LCM;
class ReceiveBuffer;
}  // namespace lcm

namespace asapp {

struct LcmCertificateLinkOptions {
  std::string url;                     ///< The team's LCM URL.
  std::string team = "asapp";          ///< Channel prefix.
  std::vector<std::uint8_t> team_key;  ///< Empty: no tags.
  int robot = 0, num_robots = 1;
  double timeout = 10.0;               ///< Seconds one operation may wait.
  double resend_period = 0.005;        ///< Seconds before the first re-send while waiting.
  double max_resend_period = 0.1;      ///< Longest interval between re-sends (they back off).
  double linger = 0.5;                 ///< Seconds of answering after the last operation.
  std::size_t max_values = 6000;       ///< Doubles per datagram (chunks below ~50 kB).
  double drop_rate = 0.0;              ///< Injected loss of received datagrams (--drop-rate).
  std::uint64_t seed = 1;              ///< Of the injected loss.
};

class LcmCertificateLink : public CertificateLink {
 public:
  /// Null with *error when LCM cannot open the URL. `view` and `graph` (the graph the view was
  /// cut from: its ids name poses on the wire) must outlive the link.
  static std::unique_ptr<LcmCertificateLink> Create(const LcmCertificateLinkOptions& options, const RobotView& view,
                                                    const PoseGraph& graph, std::string* error);
  ~LcmCertificateLink() override;  // lingers (see file comment)

  void Exchange(const Matrix& V, Matrix* V_hat) override;
  void Sum(Matrix* m) override;
  double Max(double value) override;
  std::uint64_t messages_sent() const override { return messages_; }
  std::uint64_t bytes_sent() const override { return bytes_; }
  /// 128: the coarse Gram matrix (one team sum per Linearize, robot 0's result multicast to
  /// every robot) then fits in three datagrams. At the default 512 (2 MB per sum) the robust
  /// rounds, which linearize after every accepted step, spent most of their time in it
  /// (docs/REFINEMENT.md "Over LCM").
  Index max_coarse_dimension() const override { return 128; }
  /// Datagrams dropped by the checks (for the robot's summary and tests).
  std::uint64_t rejected() const { return rejected_; }

 private:
  struct Incoming {
    int chunks = 0, rows = 0, cols = 0;
    std::vector<bool> have;
    Matrix values;
    std::vector<std::uint64_t> pose_ids;
    bool complete = false;
  };
  LcmCertificateLink(const LcmCertificateLinkOptions& options, const RobotView& view, const PoseGraph& graph,
                     std::unique_ptr<lcm::LCM> lcm);
  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  /// Publishes this robot's contribution to the current op (kept for re-sending).
  void Publish(int kind, const Matrix& values, const std::vector<std::uint64_t>& pose_ids);
  /// The [begin, end) ranges of values.data() that Publish sends, one datagram each.
  std::vector<std::pair<std::int64_t, std::int64_t>> Segments(const Matrix& values) const;
  /// Handles traffic and re-sends until `done` (throws after the timeout, naming `what`).
  template <typename Done>
  void WaitFor(const Done& done, const std::string& what);
  const Incoming* Complete(std::int64_t op, int robot, int kind) const;
  /// A team reduction: kind 2 sum, 3 max.
  void Reduce(int kind, Matrix* m);
  /// Starts the next op: its number, its list of sent datagrams, old state dropped.
  void NextOp();
  void Resend();

  LcmCertificateLinkOptions o_;
  const RobotView& view_;
  int d_;
  std::string channel_;
  std::unique_ptr<lcm::LCM> lcm_;
  std::uint64_t boot_ = 0;
  std::int64_t op_ = 0;
  static constexpr std::size_t kResentOps = 4;
  std::vector<std::vector<std::vector<std::uint8_t>>> sent_;  // per op, the last kResentOps, oldest first
  std::map<std::tuple<std::int64_t, int, int>, Incoming> in_;  // (op, robot, kind)
  std::vector<std::uint64_t> peer_boot_;
  std::vector<std::uint64_t> separator_ids_;    // this robot's separator poses, vertex ids
  std::vector<Index> separator_slots_;          // their own-pose slots
  std::vector<std::uint64_t> neighbour_ids_;    // its neighbour poses, vertex ids
  std::uint64_t messages_ = 0, bytes_ = 0, rejected_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace asapp

#endif  // ASAPP_ENGINE_LCM_CERTIFICATE_LINK_H_
