#include "asapp/transport/id_translation.h"

namespace asapp {

IdTranslatingTransport::IdTranslatingTransport(Transport& inner, const PoseGraph& graph) : inner_(inner), graph_(graph) {}

void IdTranslatingTransport::PublishSeparators(const SeparatorMessage& message) {
  scratch_ = message;
  for (std::uint64_t& p : scratch_.poses) p = graph_.id(static_cast<std::size_t>(p));  // agent indices are valid
  inner_.PublishSeparators(scratch_);
}

void IdTranslatingTransport::Poll(MessageHandler& handler) {
  target_ = &handler;
  inner_.Poll(*this);
  target_ = nullptr;
}

void IdTranslatingTransport::OnSeparators(const SeparatorMessage& message) {
  // A sender publishes all its separators to every neighbour; a per-robot graph holds only the
  // neighbour poses of its own shared edges, so ids it does not have are skipped, not fatal.
  scratch_ = message;
  scratch_.poses.clear();
  const Index b = message.d + 1;
  Index kept = 0;
  for (std::size_t k = 0; k < message.poses.size(); ++k) {
    const long index = graph_.IndexOf(message.poses[k]);
    if (index < 0) continue;
    scratch_.poses.push_back(static_cast<std::uint64_t>(index));
    if (kept != static_cast<Index>(k) && b > 0 && message.values.cols() >= (static_cast<Index>(k) + 1) * b)
      scratch_.values.middleCols(kept * b, b) = message.values.middleCols(static_cast<Index>(k) * b, b);
    ++kept;
  }
  if (kept == 0 || b <= 0 || message.values.cols() != b * static_cast<Index>(message.poses.size())) {
    ++dropped_;
    return;
  }
  scratch_.values.conservativeResize(Eigen::NoChange, kept * b);
  target_->OnSeparators(scratch_);
}

void IdTranslatingTransport::OnStatus(const StatusMessage& message) { target_->OnStatus(message); }

}  // namespace asapp
