#include "mpi_snapshot.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace asapp {

namespace {

constexpr std::size_t kHead = 3;  // updates, done, grid index

double SystemSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

MpiSnapshot::MpiSnapshot(MPI_Comm comm, const Agent& agent, int r, bool enabled) : enabled_(enabled) {
  const std::size_t values =
      static_cast<std::size_t>(r) * static_cast<std::size_t>(agent.view().dim + 1) * agent.view().own_poses.size();
  window_ = std::make_unique<mpi::SeqlockWindow>(comm, enabled ? 8 * (kHead + values) : 16);
  latest_.resize(static_cast<std::size_t>(window_->size()));
  known_.assign(static_cast<std::size_t>(window_->size()), 0);
}

void MpiSnapshot::MaybePublish(const Agent& agent, double period) {
  if (!enabled_ || !agent.ready()) return;
  const auto grid = static_cast<std::uint64_t>(std::floor(SystemSeconds() / period));
  if (grid <= published_grid_) return;
  published_grid_ = grid;
  agent.CopyState(&state_);
  out_.resize(8 * (kHead + static_cast<std::size_t>(state_.size())));
  const std::uint64_t head[kHead] = {agent.updates(), agent.done() ? 1u : 0u, grid};
  std::memcpy(out_.data(), head, sizeof(head));
  std::memcpy(out_.data() + sizeof(head), state_.data(), 8 * static_cast<std::size_t>(state_.size()));
  window_->Write(out_.data(), out_.size());
}

bool MpiSnapshot::Sample(const std::vector<std::vector<std::size_t>>& columns, int d, Matrix* X,
                         std::uint64_t* updates, int* robots_done) {
  if (!enabled_) return false;
  const Index b = d + 1;
  std::uint64_t lo = std::numeric_limits<std::uint64_t>::max(), hi = 0;
  for (int k = 0; k < window_->size(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    window_->Read(k, &known_[ku], &latest_[ku]);  // keeps the previous copy unless a fresh one came
    const std::size_t values = static_cast<std::size_t>(X->rows()) * static_cast<std::size_t>(b) * columns[ku].size();
    if (latest_[ku].size() != 8 * (kHead + values)) return false;  // not ready yet
    std::uint64_t head[kHead];
    std::memcpy(head, latest_[ku].data(), sizeof(head));
    lo = std::min(lo, head[2]);
    hi = std::max(hi, head[2]);
  }
  if (hi <= sampled_grid_) return false;                   // nothing new
  if (lo != hi && hi < lo + kMixedAfter) return false;     // the others' snapshots of `hi` are on their way
  sampled_grid_ = hi;
  *updates = 0;
  *robots_done = 0;
  for (int k = 0; k < window_->size(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    std::uint64_t head[kHead];
    std::memcpy(head, latest_[ku].data(), sizeof(head));
    *updates += head[0];
    *robots_done += head[1] != 0 ? 1 : 0;
    const std::size_t n = columns[ku].size();
    const double* v = reinterpret_cast<const double*>(latest_[ku].data() + sizeof(head));
    const Eigen::Map<const Matrix> X_k(v, X->rows(), b * static_cast<Index>(n));
    for (std::size_t j = 0; j < n; ++j) X->middleCols(static_cast<Index>(columns[ku][j]) * b, b) = X_k.middleCols(static_cast<Index>(j) * b, b);
  }
  return true;
}

}  // namespace asapp
