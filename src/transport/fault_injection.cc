#include "asapp/transport/fault_injection.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "asapp/common/errors.h"

namespace asapp {
namespace {

/// Shortest readable form of a number for an error message: 1.5, -1, nan, inf.
std::string Show(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

bool IsRate(double rate) { return rate >= 0.0 && rate < 1.0; }  // false for NaN
bool IsDelay(double seconds) { return std::isfinite(seconds) && seconds >= 0.0; }

}  // namespace

bool FaultInjectionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& e) {
    if (error) *error = e;
    return false;
  };
  const std::pair<const char*, double> rates[] = {
      {"--drop-rate", drop_rate}, {"--duplicate-rate", duplicate_rate}, {"--reorder-rate", reorder_rate}};
  for (const auto& [flag, rate] : rates)
    if (!IsRate(rate)) return fail(std::string("expected ") + flag + " in [0, 1), found '" + Show(rate) + "'");
  const std::pair<const char*, double> delays[] = {{"--latency", latency}, {"--latency-jitter", latency_jitter}};
  for (const auto& [flag, seconds] : delays)
    if (!IsDelay(seconds))
      return fail(std::string("expected ") + flag + " finite and >= 0 (seconds), found '" + Show(seconds) + "'");
  if (!std::isfinite(latency + latency_jitter))
    return fail("expected --latency + --latency-jitter finite, found '" + Show(latency + latency_jitter) + "'");
  return true;
}

FaultInjectingTransport::FaultInjectingTransport(Transport& inner, const FaultInjectionOptions& options)
    : inner_(inner), options_(options), rng_(options.seed) {
  std::string error;
  if (!options_.IsValid(&error)) throw InvalidInput("invalid fault injection options: " + error);
}

std::size_t FaultInjectingTransport::pending() const { return scheduled_.size() + (held_ ? held_->copies : 0); }

double FaultInjectingTransport::Uniform01() {
  // 53 random bits: the same numbers from every standard library (unlike uniform_real_distribution).
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

void FaultInjectingTransport::OnSeparators(const SeparatorMessage& message) {
  Message m;
  m.separators = std::make_shared<const SeparatorMessage>(message);
  arrived_.push_back(std::move(m));
}

void FaultInjectingTransport::OnStatus(const StatusMessage& message) {
  Message m;
  m.status = message;
  arrived_.push_back(std::move(m));
}

void FaultInjectingTransport::Schedule(const Message& message, double at, int copies) {
  std::deque<Key>& stream = streams_[Stream(message.robot(), message.separators == nullptr)];
  for (int c = 0; c < copies; ++c) {
    const Key key(at, next_order_++);
    scheduled_.emplace(key, message);
    stream.push_back(key);
  }
}

void FaultInjectingTransport::Poll(MessageHandler& handler) {
  arrived_.clear();
  inner_.Poll(*this);
  const double now = inner_.Now();

  bool kept_any = false;
  for (const Message& message : arrived_) {
    ++counters_.received;
    if (options_.drop_rate > 0.0 && Uniform01() < options_.drop_rate) {
      ++counters_.dropped;
      continue;
    }
    kept_any = true;
    double delay = options_.latency;
    if (options_.latency_jitter > 0.0) delay += options_.latency_jitter * Uniform01();
    if (delay > 0.0) ++counters_.delayed;
    int copies = 1;
    if (options_.duplicate_rate > 0.0 && Uniform01() < options_.duplicate_rate) {
      copies = 2;
      ++counters_.duplicated;
    }
    if (held_) {
      // This message is the held one's successor: schedule it first, the held one right after it.
      Schedule(message, now + delay, copies);
      Schedule(held_->message, std::max(held_->at, now + delay), held_->copies);
      held_.reset();
    } else if (options_.reorder_rate > 0.0 && Uniform01() < options_.reorder_rate) {
      held_ = Held{message, now + delay, copies, 0};
      ++counters_.reordered;
    } else {
      Schedule(message, now + delay, copies);
    }
  }
  arrived_.clear();
  // A held message without a successor is released by the second Poll that brings nothing new.
  if (held_ && !kept_any && ++held_->idle_polls >= 2) {
    Schedule(held_->message, held_->at, held_->copies);
    held_.reset();
  }

  // Hand over what is due, earliest first. Each message is taken out before the handler runs.
  while (!scheduled_.empty() && scheduled_.begin()->first.first <= now) {
    const auto first = scheduled_.begin();
    const Key key = first->first;
    const Message message = std::move(first->second);
    scheduled_.erase(first);
    const auto stream_it = streams_.find(Stream(message.robot(), message.separators == nullptr));
    std::deque<Key>& stream = stream_it->second;
    stream.erase(std::find(stream.begin(), stream.end(), key));
    if (stream.empty()) streams_.erase(stream_it);
    if (message.separators) {
      handler.OnSeparators(*message.separators);
    } else {
      handler.OnStatus(message.status);
    }
  }

  // Bounded memory: a sender whose messages pile up (long latency, a receiver that polls rarely)
  // loses its oldest waiting ones; receivers keep the newest by sequence number anyway. Applied
  // once what is due has been handed over, so a large batch with no latency passes unharmed.
  for (auto& [stream_key, stream] : streams_) {
    (void)stream_key;
    while (stream.size() > kMaxPendingPerStream) {
      scheduled_.erase(stream.front());
      stream.pop_front();
      ++counters_.dropped;
    }
  }
}

}  // namespace asapp
