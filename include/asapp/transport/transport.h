/// \file
/// Transport: the seam between an agent and its peers (docs/DESIGN.md "Layers").
///
/// An agent publishes its separators and its status, and periodically polls for what arrived; it
/// never knows which transport it runs on (in-process threads, simulated virtual time, MPI RMA,
/// LCM). A transport may deliver messages late, out of order, duplicated or not at all; receivers
/// keep the newest by sequence number. Agent and transport are composed: neither inherits from
/// the other.
#ifndef ASAPP_TRANSPORT_TRANSPORT_H_
#define ASAPP_TRANSPORT_TRANSPORT_H_

#include "asapp/transport/messages.h"

namespace asapp {

/// Receives messages from Transport::Poll.
class MessageHandler {
 public:
  virtual ~MessageHandler() = default;
  virtual void OnSeparators(const SeparatorMessage& message) = 0;
  virtual void OnStatus(const StatusMessage& message) = 0;
};

/// One robot's endpoint of a team network.
class Transport {
 public:
  virtual ~Transport() = default;
  /// Sends the robot's separators to its neighbours. Never blocks on a peer.
  virtual void PublishSeparators(const SeparatorMessage& message) = 0;
  /// Sends the robot's status to every robot. Never blocks on a peer.
  virtual void PublishStatus(const StatusMessage& message) = 0;
  /// Hands every message that has arrived since the last call to `handler` (maybe none).
  virtual void Poll(MessageHandler& handler) = 0;
  /// This endpoint's clock in seconds (monotonic; virtual time in simulation).
  virtual double Now() const = 0;
};

}  // namespace asapp

#endif  // ASAPP_TRANSPORT_TRANSPORT_H_
