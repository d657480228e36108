#include "asapp/transport/id_translation.h"

#include <algorithm>

namespace asapp {

IdTranslatingTransport::IdTranslatingTransport(Transport& inner, const PoseGraph& graph) : inner_(inner), graph_(graph) {}

void IdTranslatingTransport::PublishSeparators(const SeparatorMessage& message) {
  scratch_ = message;
  for (std::uint64_t& p : scratch_.poses) p = graph_.id(static_cast<std::size_t>(p));  // agent indices are valid
  for (EdgeWeight& w : scratch_.edge_weights) {
    w.i = graph_.id(static_cast<std::size_t>(w.i));
    w.j = graph_.id(static_cast<std::size_t>(w.j));
  }
  inner_.PublishSeparators(scratch_);
}

void IdTranslatingTransport::Poll(MessageHandler& handler) {
  target_ = &handler;
  inner_.Poll(*this);
  target_ = nullptr;
}

void IdTranslatingTransport::OnSeparators(const SeparatorMessage& message) {
  scratch_ = message;
  for (std::uint64_t& p : scratch_.poses) {
    const long index = graph_.IndexOf(p);
    p = index < 0 ? kUnknownPose : static_cast<std::uint64_t>(index);
  }
  // Edges with a pose this graph lacks join the sender and a third robot: not ours, dropped
  // (each (i, j) pair is kept or dropped whole, so the n-th-edge rule still holds).
  auto known = [this](EdgeWeight& w) {
    const long i = graph_.IndexOf(w.i), j = graph_.IndexOf(w.j);
    if (i < 0 || j < 0) return false;
    w.i = static_cast<std::uint64_t>(i);
    w.j = static_cast<std::uint64_t>(j);
    return true;
  };
  auto& weights = scratch_.edge_weights;
  weights.erase(std::remove_if(weights.begin(), weights.end(), [&](EdgeWeight& w) { return !known(w); }), weights.end());
  target_->OnSeparators(scratch_);
}

void IdTranslatingTransport::OnStatus(const StatusMessage& message) { target_->OnStatus(message); }

}  // namespace asapp
