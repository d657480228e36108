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
  // Keep the blocks of poses this graph knows: a per-robot graph holds only the neighbour poses
  // of its own shared edges, while a sender publishes all of its separators.
  const Index b = static_cast<Index>(message.d + 1);
  scratch_ = message;
  scratch_.poses.clear();
  Index kept = 0;
  for (std::size_t k = 0; k < message.poses.size(); ++k) {
    const long index = graph_.IndexOf(message.poses[k]);
    if (index < 0) {
      ++unknown_poses_;
      continue;
    }
    if (static_cast<Index>(k) != kept && (static_cast<Index>(k) + 1) * b <= message.values.cols())
      scratch_.values.middleCols(kept * b, b) = message.values.middleCols(static_cast<Index>(k) * b, b);
    scratch_.poses.push_back(static_cast<std::uint64_t>(index));
    ++kept;
  }
  if (kept == 0 && !message.poses.empty()) {
    ++dropped_;
    return;
  }
  if (kept * b <= scratch_.values.cols()) scratch_.values.conservativeResize(Eigen::NoChange, kept * b);
  target_->OnSeparators(scratch_);
}

void IdTranslatingTransport::OnStatus(const StatusMessage& message) { target_->OnStatus(message); }

}  // namespace asapp
