#include "mpi_snapshot.h"

#include <cstring>

namespace asapp {

MpiSnapshot::MpiSnapshot(MPI_Comm comm, const Agent& agent, int r, bool enabled) : enabled_(enabled) {
  const std::size_t values =
      static_cast<std::size_t>(r) * static_cast<std::size_t>(agent.view().dim + 1) * agent.view().own_poses.size();
  window_ = std::make_unique<mpi::SeqlockWindow>(comm, enabled ? 8 * (2 + values) : 16);
  latest_.resize(static_cast<std::size_t>(window_->size()));
  known_.assign(static_cast<std::size_t>(window_->size()), 0);
}

void MpiSnapshot::MaybePublish(const Agent& agent, double now, double period) {
  if (!enabled_ || now < next_ || !agent.ready()) return;
  next_ = now + period;
  agent.CopyState(&state_);
  out_.resize(8 * (2 + static_cast<std::size_t>(state_.size())));
  const std::uint64_t head[2] = {agent.updates(), agent.done() ? 1u : 0u};
  std::memcpy(out_.data(), head, sizeof(head));
  std::memcpy(out_.data() + sizeof(head), state_.data(), 8 * static_cast<std::size_t>(state_.size()));
  window_->Write(out_.data(), out_.size());
}

bool MpiSnapshot::Sample(const std::vector<std::vector<std::size_t>>& columns, int d, Matrix* X,
                         std::uint64_t* updates, int* robots_done) {
  if (!enabled_) return false;
  const Index b = d + 1;
  *updates = 0;
  *robots_done = 0;
  for (int k = 0; k < window_->size(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    window_->Read(k, &known_[ku], &latest_[ku]);  // keeps the previous copy unless a fresh one came
    const std::size_t n = columns[ku].size();
    const std::size_t values = static_cast<std::size_t>(X->rows()) * static_cast<std::size_t>(b) * n;
    if (latest_[ku].size() != 8 * (2 + values)) return false;  // not ready yet
    std::uint64_t head[2];
    std::memcpy(head, latest_[ku].data(), sizeof(head));
    *updates += head[0];
    *robots_done += head[1] != 0 ? 1 : 0;
    const double* v = reinterpret_cast<const double*>(latest_[ku].data() + sizeof(head));
    const Eigen::Map<const Matrix> X_k(v, X->rows(), b * static_cast<Index>(n));
    for (std::size_t j = 0; j < n; ++j) X->middleCols(static_cast<Index>(columns[ku][j]) * b, b) = X_k.middleCols(static_cast<Index>(j) * b, b);
  }
  return true;
}

}  // namespace asapp
