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
  scratch_ = message;
  for (std::uint64_t& p : scratch_.poses) {
    const long index = graph_.IndexOf(p);
    p = index < 0 ? kUnknownPose : static_cast<std::uint64_t>(index);
  }
  target_->OnSeparators(scratch_);
}

void IdTranslatingTransport::OnStatus(const StatusMessage& message) { target_->OnStatus(message); }

}  // namespace asapp
