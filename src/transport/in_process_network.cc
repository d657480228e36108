#include "asapp/transport/in_process_network.h"

#include <deque>

#include "asapp/common/check.h"

namespace asapp {

struct InProcessNetwork::Mailbox {
  struct Item {
    double at = 0.0;
    bool is_status = false;
    SeparatorMessage separators;
    StatusMessage status;
  };
  std::mutex mutex;
  std::deque<Item> items;  // guarded by mutex; ascending `at` (constant latency)
  std::deque<Item> due;    // owner thread only
};

class InProcessNetwork::EndpointImpl : public Transport {
 public:
  EndpointImpl(InProcessNetwork* network, int robot) : network_(network), robot_(robot) {}
  void PublishSeparators(const SeparatorMessage& m) override {
    const double at = network_->Now() + network_->options_.latency;
    for (int to : network_->neighbours_[static_cast<std::size_t>(robot_)]) network_->Deliver(to, &m, nullptr, at);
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

void InProcessNetwork::Deliver(int to, const SeparatorMessage* sep, const StatusMessage* status, double at) {
  Mailbox& box = *mailboxes_[static_cast<std::size_t>(to)];
  Mailbox::Item item;
  item.at = at;
  item.is_status = status != nullptr;
  if (sep) item.separators = *sep;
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
  while (!box.due.empty()) {
    const Mailbox::Item& item = box.due.front();
    if (item.is_status) {
      handler.OnStatus(item.status);
    } else {
      handler.OnSeparators(item.separators);
    }
    box.due.pop_front();
  }
}

}  // namespace asapp
