/// \file
/// FaultInjectingTransport: a Transport decorator that makes any transport misbehave the way a
/// real network may (transport.h: "late, out of order, duplicated or not at all"), reproducibly
/// from a seed, so agents can be tested against it. Publishing and the clock pass straight through
/// to the wrapped transport; faults are applied on the receiving side, in Poll:
///
///  - each received message is dropped with probability drop_rate;
///  - a kept one is scheduled for delivery at inner.Now() + latency + U[0, latency_jitter);
///  - with probability duplicate_rate it is delivered twice (two identical copies);
///  - with probability reorder_rate it is held back and delivered after the next kept message that
///    arrives (one message is held at a time); a held message with nothing after it is released
///    by the second Poll that brings nothing new, so nothing is held forever.
///
/// Each Poll hands over every scheduled message whose delivery time has come, in delivery-time
/// order (ties: the order they were scheduled in). Separators and status records go through the
/// same rules. Memory is bounded: after each Poll at most kMaxPendingPerStream messages wait per
/// (sender, kind); beyond that the oldest waiting ones are dropped (and counted as dropped). With
/// every rate 0 and no latency the decorator hands over exactly what the inner transport did, in
/// the same order, however large the batch.
///
/// Not thread-safe: it belongs to one robot's loop, like the endpoint it wraps.
#ifndef ASAPP_TRANSPORT_FAULT_INJECTION_H_
#define ASAPP_TRANSPORT_FAULT_INJECTION_H_

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "asapp/transport/transport.h"

namespace asapp {

/// What FaultInjectingTransport does to received messages. Defaults: nothing (pass-through).
struct FaultInjectionOptions {
  double drop_rate = 0.0;       ///< Probability that a received message is lost, in [0, 1).
  double duplicate_rate = 0.0;  ///< Probability that a kept message is delivered twice, in [0, 1).
  double reorder_rate = 0.0;    ///< Probability that a kept message is held behind its successor, in [0, 1).
  double latency = 0.0;         ///< Seconds added to every received message (finite, >= 0).
  double latency_jitter = 0.0;  ///< Uniform extra delay in [0, latency_jitter) seconds (finite, >= 0).
  std::uint64_t seed = 1;       ///< Seed of the fault coin flips: same seed, same faults.

  /// True when usable; otherwise false with `error` (if not null) naming the offending CLI flag,
  /// e.g. "expected --drop-rate in [0, 1), found '1.5'".
  bool IsValid(std::string* error) const;
};

/// What the faults did so far; all counts are of received messages (not publications).
struct FaultInjectionCounters {
  std::uint64_t received = 0;    ///< Messages the inner transport handed over.
  std::uint64_t dropped = 0;     ///< Lost: by the drop_rate coin, or the oldest of a full stream.
  std::uint64_t duplicated = 0;  ///< Messages delivered twice.
  std::uint64_t reordered = 0;   ///< Messages held back behind their successor.
  std::uint64_t delayed = 0;     ///< Messages given a nonzero added delay (latency + jitter > 0).
};

/// See file comment. `inner` must outlive it.
class FaultInjectingTransport : public Transport, private MessageHandler {
 public:
  /// Most messages that may wait for delivery per (sender robot, message kind).
  static constexpr std::size_t kMaxPendingPerStream = 64;

  /// Throws InvalidInput (common/errors.h) with the IsValid message when `options` are invalid.
  FaultInjectingTransport(Transport& inner, const FaultInjectionOptions& options);

  void PublishSeparators(const SeparatorMessage& message) override { inner_.PublishSeparators(message); }
  void PublishStatus(const StatusMessage& message) override { inner_.PublishStatus(message); }
  /// Polls the inner transport, applies the faults to what arrived, and hands `handler` every
  /// message that is due by inner.Now().
  void Poll(MessageHandler& handler) override;
  double Now() const override { return inner_.Now(); }

  const FaultInjectionCounters& counters() const { return counters_; }
  const FaultInjectionOptions& options() const { return options_; }
  /// Messages received and kept but not yet handed over (scheduled ones, plus the held one).
  std::size_t pending() const;

 private:
  /// One received message; a separator message's copy is shared by its duplicates.
  struct Message {
    std::shared_ptr<const SeparatorMessage> separators;  // null for a status record
    StatusMessage status;
    int robot() const { return separators ? separators->robot : status.robot; }
  };
  struct Held {
    Message message;
    double at = 0.0;
    int copies = 1;
    int idle_polls = 0;  // Polls since it was held that brought nothing new
  };
  using Key = std::pair<double, std::uint64_t>;  // (delivery time, scheduling order)
  using Stream = std::pair<int, bool>;           // (sender robot, is status)

  void OnSeparators(const SeparatorMessage& message) override;
  void OnStatus(const StatusMessage& message) override;
  void Schedule(const Message& message, double at, int copies);
  double Uniform01();

  Transport& inner_;
  FaultInjectionOptions options_;
  std::mt19937_64 rng_;
  FaultInjectionCounters counters_;
  std::vector<Message> arrived_;           // filled by the inner Poll, consumed by ours
  std::map<Key, Message> scheduled_;       // waiting for their delivery time
  std::map<Stream, std::deque<Key>> streams_;  // scheduled_ keys per stream, oldest first
  std::optional<Held> held_;               // the message held back for reordering
  std::uint64_t next_order_ = 0;
};

}  // namespace asapp

#endif  // ASAPP_TRANSPORT_FAULT_INJECTION_H_
