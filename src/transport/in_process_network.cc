#include "asapp/transport/in_process_network.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>

#include "asapp/common/check.h"

namespace asapp {

struct InProcessNetwork::Mailbox {
  struct Item {
    double at = 0.0;          // delivery time
    std::uint64_t stamp = 0;  // arrival order in this mailbox
    std::shared_ptr<const SeparatorMessage> separators;  // one copy per publication, shared
    StatusMessage status;                                 // when separators is null
  };
  /// One sender's messages of one kind, in delivery order (coalescing mode).
  using Slot = std::deque<Item>;

  explicit Mailbox(std::size_t robots) : separators_from(robots), status_from(robots) {}

  mutable std::mutex mutex;
  std::uint64_t next_stamp = 0;     // guarded by mutex
  std::deque<Item> items;           // guarded by mutex; every-message mode, ascending `at`
  std::vector<Slot> separators_from;  // guarded by mutex; coalescing mode, per sender
  std::vector<Slot> status_from;      // guarded by mutex; coalescing mode, per sender
  std::vector<Item> due;            // owner thread only
};

class InProcessNetwork::EndpointImpl : public Transport {
 public:
  EndpointImpl(InProcessNetwork* network, int robot) : network_(network), robot_(robot) {}
  void PublishSeparators(const SeparatorMessage& m) override {
    const double at = network_->Now() + network_->options_.latency;
    const auto shared = std::make_shared<const SeparatorMessage>(m);
    for (int to : network_->neighbours_[static_cast<std::size_t>(robot_)])
      network_->Deliver(to, robot_, shared, nullptr, at);
  }
  void PublishStatus(const StatusMessage& s) override {
    const double at = network_->Now() + network_->options_.latency;
    for (int to = 0; to < static_cast<int>(network_->mailboxes_.size()); ++to)
      if (to != robot_) network_->Deliver(to, robot_, nullptr, &s, at);
  }
  void Poll(MessageHandler& handler) override { network_->Drain(robot_, handler); }
  double Now() const override { return network_->Now(); }

 private:
  InProcessNetwork* network_;
  int robot_;
};

InProcessNetwork::InProcessNetwork(std::vector<std::vector<int>> neighbours, const InProcessNetworkOptions& options)
    : neighbours_(std::move(neighbours)), options_(options), start_(std::chrono::steady_clock::now()) {
  for (std::size_t k = 0; k < neighbours_.size(); ++k)
    mailboxes_.push_back(std::make_unique<Mailbox>(neighbours_.size()));
}

InProcessNetwork::~InProcessNetwork() = default;

std::unique_ptr<Transport> InProcessNetwork::Endpoint(int robot) {
  ASAPP_CHECK(robot >= 0 && robot < static_cast<int>(mailboxes_.size())) << "no robot " << robot;
  return std::make_unique<EndpointImpl>(this, robot);
}

double InProcessNetwork::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::size_t InProcessNetwork::Held(int robot) const {
  const Mailbox& box = *mailboxes_.at(static_cast<std::size_t>(robot));
  std::lock_guard<std::mutex> lock(box.mutex);
  std::size_t n = box.items.size();
  for (const Mailbox::Slot& slot : box.separators_from) n += slot.size();
  for (const Mailbox::Slot& slot : box.status_from) n += slot.size();
  return n;
}

void InProcessNetwork::Deliver(int to, int from, std::shared_ptr<const SeparatorMessage> sep,
                               const StatusMessage* status, double at) {
  Mailbox& box = *mailboxes_[static_cast<std::size_t>(to)];
  Mailbox::Item item;
  item.at = at;
  item.separators = std::move(sep);
  if (status) item.status = *status;
  const double now = Now();
  std::lock_guard<std::mutex> lock(box.mutex);
  item.stamp = box.next_stamp++;
  if (!options_.coalesce) {
    box.items.push_back(std::move(item));
    return;
  }
  Mailbox::Slot& slot = (item.separators ? box.separators_from : box.status_from)[static_cast<std::size_t>(from)];
  // In flight, one message per latency / kLatencySlots: a newer one in the same interval
  // replaces the one there (it would only ever be handed on in its place, a little later).
  const double width = options_.latency / InProcessNetworkOptions::kLatencySlots;
  const bool same_interval = width > 0.0 && !slot.empty() && slot.back().at > now &&
                             std::floor(slot.back().at / width) == std::floor(item.at / width);
  if (same_interval) {
    slot.back() = std::move(item);
  } else {
    slot.push_back(std::move(item));
  }
  // Of the due messages only the newest can ever be handed on.
  while (slot.size() >= 2 && slot[1].at <= now) slot.pop_front();
}

void InProcessNetwork::Drain(int robot, MessageHandler& handler) {
  Mailbox& box = *mailboxes_[static_cast<std::size_t>(robot)];
  const double now = Now();
  box.due.clear();
  {
    std::lock_guard<std::mutex> lock(box.mutex);
    while (!box.items.empty() && box.items.front().at <= now) {
      box.due.push_back(std::move(box.items.front()));
      box.items.pop_front();
    }
    for (auto* slots : {&box.separators_from, &box.status_from}) {
      for (Mailbox::Slot& slot : *slots) {
        if (slot.empty() || slot.front().at > now) continue;
        while (slot.size() >= 2 && slot[1].at <= now) slot.pop_front();
        box.due.push_back(std::move(slot.front()));
        slot.pop_front();
      }
    }
  }
  // Across senders and kinds, in the order they arrived.
  std::sort(box.due.begin(), box.due.end(),
            [](const Mailbox::Item& a, const Mailbox::Item& b) { return a.stamp < b.stamp; });
  for (const Mailbox::Item& item : box.due) {
    if (item.separators) {
      handler.OnSeparators(*item.separators);
    } else {
      handler.OnStatus(item.status);
    }
  }
  box.due.clear();
}

}  // namespace asapp
