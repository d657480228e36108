/// \file
/// InProcessNetwork: the transport of the `threads` executor. One mailbox per robot; a published
/// message is put into each recipient's mailbox with a delivery time (send time + latency) and
/// handed over by the recipient's next Poll once that time has passed. Separators go to the
/// sender's neighbours only, status records to everyone. Thread-safe; no call blocks on a peer
/// (a mailbox lock is held only to push or to take out due messages).
#ifndef ASAPP_TRANSPORT_IN_PROCESS_NETWORK_H_
#define ASAPP_TRANSPORT_IN_PROCESS_NETWORK_H_

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "asapp/transport/transport.h"

namespace asapp {

/// Options of the in-process network.
struct InProcessNetworkOptions {
  double latency = 0.0;  ///< Added in-flight latency of every message, seconds.
  /// Newest wins, as over MPI and LCM: a Poll hands on only the newest due message of each
  /// sender and kind (separators, status); receivers keep the newest by sequence anyway. The
  /// mailbox then holds a bounded number of messages per sender and kind, however fast the
  /// senders publish and however late the receiver polls: one without latency, at most
  /// kLatencySlots + 2 with it (messages in flight are thinned to one per latency / kLatencySlots,
  /// the newest of each, so of a steady sender a handed-on message is at most
  /// 2 latency / kLatencySlots older than the newest due one). Off: every message, in publication order, and no bound (tests).
  bool coalesce = false;
  static constexpr int kLatencySlots = 16;
};

/// The shared medium; create endpoints with Endpoint(robot).
class InProcessNetwork {
 public:
  /// `neighbours[a]`: robots that receive robot a's separators.
  InProcessNetwork(std::vector<std::vector<int>> neighbours, const InProcessNetworkOptions& options);
  ~InProcessNetwork();

  /// Robot `robot`'s endpoint; the network must outlive it.
  std::unique_ptr<Transport> Endpoint(int robot);
  /// Seconds since the network was created (steady clock).
  double Now() const;
  /// Messages held in robot `robot`'s mailbox, due or in flight (tests, memory bounds).
  std::size_t Held(int robot) const;

 private:
  class EndpointImpl;
  struct Mailbox;
  void Deliver(int to, int from, std::shared_ptr<const SeparatorMessage> sep, const StatusMessage* status, double at);
  void Drain(int robot, MessageHandler& handler);

  std::vector<std::vector<int>> neighbours_;
  InProcessNetworkOptions options_;
  std::chrono::steady_clock::time_point start_;
  std::vector<std::unique_ptr<Mailbox>> mailboxes_;
};

}  // namespace asapp

#endif  // ASAPP_TRANSPORT_IN_PROCESS_NETWORK_H_
