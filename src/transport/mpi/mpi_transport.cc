#include "transport/mpi/mpi_transport.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "transport/mpi/mpi_env.h"

namespace asapp::mpi {
namespace {

constexpr std::size_t kSeparatorHeaderWords = 10;
constexpr std::size_t kStatusWords = 11;
constexpr std::size_t kMaxPending = 1024;  // messages held back by --latency

// Every field travels as one 8-byte word (unsigned, or the bits of a double).
class WordWriter {
 public:
  explicit WordWriter(std::vector<unsigned char>* out) : out_(out) { out_->clear(); }
  void U(std::uint64_t v) { Raw(&v); }
  void D(double v) { Raw(&v); }
  void Doubles(const double* p, std::size_t n) {
    const std::size_t at = out_->size();
    out_->resize(at + 8 * n);
    if (n > 0) std::memcpy(out_->data() + at, p, 8 * n);
  }

 private:
  void Raw(const void* p) {
    const std::size_t at = out_->size();
    out_->resize(at + 8);
    std::memcpy(out_->data() + at, p, 8);
  }
  std::vector<unsigned char>* out_;
};

class WordReader {
 public:
  explicit WordReader(const std::vector<unsigned char>& in) : in_(in) {}
  bool Has(std::size_t words) const { return at_ + 8 * words <= in_.size(); }
  std::uint64_t U() { std::uint64_t v = 0; Raw(&v); return v; }
  double D() { double v = 0; Raw(&v); return v; }
  void Doubles(double* p, std::size_t n) {
    if (n > 0) std::memcpy(p, in_.data() + at_, 8 * n);
    at_ += 8 * n;
  }

 private:
  void Raw(void* p) {
    std::memcpy(p, in_.data() + at_, 8);
    at_ += 8;
  }
  const std::vector<unsigned char>& in_;
  std::size_t at_ = 0;
};

bool DecodeSeparators(const std::vector<unsigned char>& in, int size, SeparatorMessage* m) {
  WordReader r(in);
  if (!r.Has(kSeparatorHeaderWords)) return false;
  const std::uint64_t robot = r.U();
  m->sequence = r.U();
  m->send_time = r.D();
  m->iteration = r.U();
  m->global_stamp = r.U();
  // Flags word: bit 0 aligned, bits 1-2 the distributed chordal phase (0 optimisation, 1, 2),
  // bits 8-31 the spanning-tree depth.
  const std::uint64_t flags = r.U();
  m->aligned = (flags & 1) != 0;
  const std::optional<SeparatorPhase> phase = SeparatorPhaseFromCode(static_cast<std::int64_t>((flags >> 1) & 0x7f));
  const std::uint64_t depth = flags >> 8;
  if (!phase || depth >= static_cast<std::uint64_t>(size)) return false;
  m->phase = *phase;
  m->tree_depth = static_cast<int>(depth);
  const std::uint64_t d = r.U(), rank = r.U(), k = r.U(), cols = r.U();
  if (robot >= static_cast<std::uint64_t>(size) || d < 1 || d > 3 || rank < d || rank > 1000 || cols != k * (d + 1) ||
      !r.Has(k + rank * cols))
    return false;
  m->robot = static_cast<int>(robot);
  m->d = static_cast<int>(d);
  m->r = static_cast<int>(rank);
  m->poses.resize(k);
  for (std::uint64_t& id : m->poses) id = r.U();
  m->values.resize(static_cast<Index>(rank), static_cast<Index>(cols));
  r.Doubles(m->values.data(), static_cast<std::size_t>(rank * cols));
  // Edge weights: a count, then (i, j, weight) words; checked like the poses.
  m->edge_weights.clear();
  if (!r.Has(1)) return false;
  const std::uint64_t n = r.U();
  if (n > (in.size() / 8) || !r.Has(3 * n)) return false;
  m->edge_weights.resize(n);
  for (EdgeWeight& w : m->edge_weights) {
    w.i = r.U();
    w.j = r.U();
    w.weight = r.D();
    if (!(w.weight >= 0.0 && w.weight <= 1.0)) return false;
  }
  return true;
}

bool DecodeStatus(const std::vector<unsigned char>& in, int size, StatusMessage* m, bool* stop) {
  WordReader r(in);
  if (!r.Has(kStatusWords)) return false;
  const std::uint64_t robot = r.U();
  if (robot >= static_cast<std::uint64_t>(size)) return false;
  m->robot = static_cast<int>(robot);
  m->sequence = r.U();
  m->send_time = r.D();
  m->iteration = r.U();
  m->gradnorm = r.D();
  m->ready = r.U() != 0;
  m->done = r.U() != 0;
  *stop = r.U() != 0;
  m->settled = r.U() != 0;
  m->gnc_max_r2 = r.D();
  const std::uint64_t stage = r.U();
  if (std::isnan(m->gnc_max_r2) || stage > (1u << 20)) return false;
  m->gnc_stage = static_cast<int>(stage);
  return true;
}

}  // namespace

std::size_t SeparatorWireBytes(std::size_t poses, int r, int d, std::size_t edge_weights) {
  return 8 * (kSeparatorHeaderWords + poses + static_cast<std::size_t>(r) * static_cast<std::size_t>(d + 1) * poses +
              1 + 3 * edge_weights);
}

MpiTransport::MpiTransport(MPI_Comm comm, std::vector<int> neighbours, std::size_t max_separator_poses, int r, int d,
                           const MpiTransportOptions& options, std::chrono::steady_clock::time_point origin)
    : neighbours_(std::move(neighbours)), options_(options), origin_(origin) {
  {
    MpiCallLock lock;
    CheckMpi(MPI_Comm_dup(comm, &comm_), "MPI_Comm_dup (transport)");
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  separators_ =
      std::make_unique<SeqlockWindow>(comm_, SeparatorWireBytes(max_separator_poses, r, d, options_.max_edge_weights));
  status_ = std::make_unique<SeqlockWindow>(comm_, 8 * kStatusWords);
  // Shared-memory windows (every rank on one node) are read by loads and need nobody's progress.
  const bool shared = separators_->shared() && status_->shared();
  progress_ = std::make_unique<MpiProgressThread>(
      comm_, shared && !options_.progress_when_shared ? 0.0 : options_.progress_period);
  known_separators_.assign(static_cast<std::size_t>(size_), 0);
  known_status_.assign(static_cast<std::size_t>(size_), 0);
  last_status_.robot = rank_;
}

MpiTransport::~MpiTransport() {
  progress_.reset();
  status_.reset();
  separators_.reset();
  MpiCallLock lock;
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

double MpiTransport::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

void MpiTransport::PublishSeparators(const SeparatorMessage& m) {
  WordWriter w(&buffer_);
  w.U(static_cast<std::uint64_t>(m.robot));
  w.U(m.sequence);
  w.D(m.send_time);
  w.U(m.iteration);
  w.U(m.global_stamp);
  w.U((m.aligned ? 1u : 0u) | (static_cast<std::uint64_t>(SeparatorPhaseCode(m.phase)) << 1) |
      (static_cast<std::uint64_t>(m.tree_depth) << 8));
  w.U(static_cast<std::uint64_t>(m.d));
  w.U(static_cast<std::uint64_t>(m.r));
  w.U(m.poses.size());
  w.U(static_cast<std::uint64_t>(m.values.cols()));
  for (std::uint64_t id : m.poses) w.U(id);
  w.Doubles(m.values.data(), static_cast<std::size_t>(m.values.size()));
  const std::size_t n = std::min(m.edge_weights.size(), options_.max_edge_weights);  // the window's room
  w.U(n);
  for (std::size_t k = 0; k < n; ++k) {
    w.U(m.edge_weights[k].i);
    w.U(m.edge_weights[k].j);
    w.D(m.edge_weights[k].weight);
  }
  separators_->Write(buffer_.data(), buffer_.size());
}

void MpiTransport::PublishStatus(const StatusMessage& m) {
  last_status_ = m;
  WriteStatus();
}

void MpiTransport::RequestStop() {
  stop_requested_ = true;
  WriteStatus();
}

void MpiTransport::WriteStatus() {
  std::vector<unsigned char> out;
  WordWriter w(&out);
  w.U(static_cast<std::uint64_t>(rank_));
  w.U(last_status_.sequence);
  w.D(last_status_.send_time);
  w.U(last_status_.iteration);
  w.D(last_status_.gradnorm);
  w.U(last_status_.ready ? 1 : 0);
  w.U(last_status_.done ? 1 : 0);
  w.U(stop_requested_ ? 1 : 0);
  w.U(last_status_.settled ? 1 : 0);
  w.D(last_status_.gnc_max_r2);
  w.U(static_cast<std::uint64_t>(std::max(0, last_status_.gnc_stage)));
  status_->Write(out.data(), out.size());
}

void MpiTransport::Poll(MessageHandler& handler) {
  const double now = Now();
  for (int from : neighbours_) {
    if (separators_->Read(from, &known_separators_[static_cast<std::size_t>(from)], &buffer_,
                          options_.max_read_attempts) != SeqlockWindow::ReadStatus::kFresh)
      continue;
    if (!DecodeSeparators(buffer_, size_, &scratch_)) continue;
    if (options_.latency > 0.0) {
      Pending p;
      p.due = now + options_.latency;
      p.separators = scratch_;
      if (pending_.size() >= kMaxPending) pending_.pop_front();  // bounded memory: newest wins anyway
      pending_.push_back(std::move(p));
    } else {
      handler.OnSeparators(scratch_);
    }
  }
  if (now >= next_status_poll_) {
    next_status_poll_ = now + options_.status_poll_period;
    for (int from = 0; from < size_; ++from) {
      if (from == rank_) continue;
      if (status_->Read(from, &known_status_[static_cast<std::size_t>(from)], &buffer_, options_.max_read_attempts) !=
          SeqlockWindow::ReadStatus::kFresh)
        continue;
      Pending p;
      bool stop = false;
      if (!DecodeStatus(buffer_, size_, &p.status, &stop)) continue;
      if (stop) peer_stop_.store(true, std::memory_order_relaxed);
      if (p.status.sequence == 0) continue;  // only a stop flag so far
      if (options_.latency > 0.0) {
        p.due = now + options_.latency;
        p.is_status = true;
        pending_.push_back(std::move(p));
      } else {
        handler.OnStatus(p.status);
      }
    }
  }
  Deliver(handler, now);
}

void MpiTransport::Deliver(MessageHandler& handler, double now) {
  while (!pending_.empty() && pending_.front().due <= now) {
    const Pending& p = pending_.front();
    if (p.is_status) {
      handler.OnStatus(p.status);
    } else {
      handler.OnSeparators(p.separators);
    }
    pending_.pop_front();
  }
}

}  // namespace asapp::mpi
