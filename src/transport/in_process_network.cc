#include "asapp/transport/in_process_network.h"

#include <algorithm>
#include <deque>

#include "asapp/common/check.h"

namespace asapp {

struct InProcessNetwork::Mailbox {
  struct Item {
    double at = 0.0;
    std::shared_ptr<const SeparatorMessage> separators;  // one copy per publication, shared
    StatusMessage status;                                 // when separators is null
  };
  std::mutex mutex;
  std::deque<Item> items;  // guarded by mutex; ascending `at` (constant latency)
  std::deque<Item> due;    // owner thread only
  std::vector<char> newest;  // owner thread only: due[k] is its sender's newest separators
  std::vector<int> senders;  // owner thread only
};

class InProcessNetwork::EndpointImpl : public Transport {
 public:
  EndpointImpl(InProcessNetwork* network, int robot) : network_(network), robot_(robot) {}
  void PublishSeparators(const SeparatorMessage& m) override {
    const double at = network_->Now() + network_->options_.latency;
    const auto shared = std::make_shared<const SeparatorMessage>(m);
    for (int to : network_->neighbours_[static_cast<std::size_t>(robot_)]) network_->Deliver(to, shared, nullptr, at);
  }
  void PublishStatus(const StatusMessage& s) override {
    const double at = network_->Now() + network_->options_.latency;
    for (int to = 0; to < static_cast<int>(network_->mailboxes_.size()); ++to)
      if (to != robot_) network_->Deliver(to, nullptr, &s, at);
  }
  void Poll(MessageHandler& handler) override { network_->Drain(robot_, handler); }
  double Now() const override { return network_->Now(); }

 private:
  InProcessNetwork* network_;
  int robot_;
};

InProcessNetwork::InProcessNetwork(std::vector<std::vector<int>> neighbours, const InProcessNetworkOptions& options)
    : neighbours_(std::move(neighbours)), options_(options), start_(std::chrono::steady_clock::now()) {
  for (std::size_t k = 0; k < neighbours_.size(); ++k) mailboxes_.push_back(std::make_unique<Mailbox>());
}

InProcessNetwork::~InProcessNetwork() = default;

std::unique_ptr<Transport> InProcessNetwork::Endpoint(int robot) {
  ASAPP_CHECK(robot >= 0 && robot < static_cast<int>(mailboxes_.size())) << "no robot " << robot;
  return std::make_unique<EndpointImpl>(this, robot);
}

double InProcessNetwork::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void InProcessNetwork::Deliver(int to, std::shared_ptr<const SeparatorMessage> sep, const StatusMessage* status,
                               double at) {
  Mailbox& box = *mailboxes_[static_cast<std::size_t>(to)];
  Mailbox::Item item;
  item.at = at;
  item.separators = std::move(sep);
  if (status) item.status = *status;
  std::lock_guard<std::mutex> lock(box.mutex);
  box.items.push_back(std::move(item));
}

void InProcessNetwork::Drain(int robot, MessageHandler& handler) {
  Mailbox& box = *mailboxes_[static_cast<std::size_t>(robot)];
  const double now = Now();
  {
    std::lock_guard<std::mutex> lock(box.mutex);
    while (!box.items.empty() && box.items.front().at <= now) {
      box.due.push_back(std::move(box.items.front()));
      box.items.pop_front();
    }
  }
  // Separators a later due message of the same sender supersedes are skipped: the receiver
  // keeps the newest anyway, and a robot back from a descheduled time slice finds many.
  box.newest.assign(box.due.size(), 0);
  box.senders.clear();
  for (std::size_t k = box.due.size(); k-- > 0;) {
    if (!box.due[k].separators) continue;
    const int from = box.due[k].separators->robot;
    if (std::find(box.senders.begin(), box.senders.end(), from) != box.senders.end()) continue;
    box.senders.push_back(from);
    box.newest[k] = 1;
  }
  if (!options_.coalesce) box.newest.assign(box.due.size(), 1);
  for (std::size_t k = 0; k < box.due.size(); ++k) {
    const Mailbox::Item& item = box.due[k];
    if (!item.separators) {
      handler.OnStatus(item.status);
    } else if (box.newest[k]) {
      handler.OnSeparators(*item.separators);
    }
  }
  box.due.clear();
}

}  // namespace asapp
