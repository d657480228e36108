// The team's verification over LCM (see engine/lcm_certificate_link.h).
#include "engine/lcm_certificate_link.h"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "transport/lcm/lcm_auth.h"
#include "transport/lcm/lcm_wire.h"

namespace asapp {
namespace {

constexpr int kBlocks = 1, kSumShare = 2, kMaxShare = 3, kResult = 4;
constexpr int kMaxChunks = 10000;
constexpr std::int64_t kMaxEntries = 100000000;

double Clock() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

std::unique_ptr<LcmCertificateLink> LcmCertificateLink::Create(const LcmCertificateLinkOptions& options,
                                                               const RobotView& view, const PoseGraph& graph,
                                                               std::string* error) {
  auto lcm = std::make_unique<lcm::LCM>(options.url);
  if (!lcm->good()) {
    if (error) *error = "LCM could not open '" + options.url + "' for the verification";
    return nullptr;
  }
  return std::unique_ptr<LcmCertificateLink>(new LcmCertificateLink(options, view, graph, std::move(lcm)));
}

LcmCertificateLink::LcmCertificateLink(const LcmCertificateLinkOptions& options, const RobotView& view,
                                       const PoseGraph& graph, std::unique_ptr<lcm::LCM> lcm)
    : o_(options),
      view_(view),
      d_(view.dim),
      channel_(options.team + "/verify"),
      lcm_(std::move(lcm)),
      rng_(options.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(options.robot)) {
  boot_ = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  peer_boot_.assign(static_cast<std::size_t>(o_.num_robots), 0);
  for (std::size_t pose : view.separators) {
    separator_ids_.push_back(graph.id(pose));
    separator_slots_.push_back(static_cast<Index>(
        std::lower_bound(view.own_poses.begin(), view.own_poses.end(), pose) - view.own_poses.begin()));
  }
  for (std::size_t pose : view.neighbour_poses) neighbour_ids_.push_back(graph.id(pose));
  lcm_->subscribe(channel_, &LcmCertificateLink::OnRaw, this);
}

LcmCertificateLink::~LcmCertificateLink() {
  // Answer for a while: a peer may still wait for what we sent last.
  const double end = Clock() + o_.linger;
  double next = 0.0, period = o_.resend_period;
  while (Clock() < end) {
    if (Clock() >= next) {
      Resend();
      next = Clock() + period;
      period = std::min(2.0 * period, o_.max_resend_period);
    }
    lcm_->handleTimeout(5);
  }
}

void LcmCertificateLink::OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  if (channel != channel_) return;
  if (o_.drop_rate > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < o_.drop_rate) return;
  const auto* data = static_cast<const std::uint8_t*>(rbuf->data);
  std::size_t size = rbuf->data_size;
  if (!o_.team_key.empty() && !lcm_auth::Open(o_.team_key, channel, data, size, &size)) return void(++rejected_);
  if (!lcm_wire::CheckLayout(lcm_wire::WireType::kVerify, data, size)) return void(++rejected_);
  asapp_lcm::verify_t w{};
  if (w.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) return void(++rejected_);
  if (w.robot == o_.robot) return;  // our own, looped back
  const auto reject = [this] { ++rejected_; };
  if (w.num_robots != o_.num_robots || w.robot < 0 || w.robot >= o_.num_robots) return reject();
  if (w.kind < kBlocks || w.kind > kResult || (w.kind == kResult && w.robot != 0)) return reject();
  if (w.chunks < 1 || w.chunks > kMaxChunks || w.chunk < 0 || w.chunk >= w.chunks) return reject();
  const std::int64_t entries = static_cast<std::int64_t>(w.rows) * w.cols;
  if (w.rows < 1 || w.cols < 1 || entries > kMaxEntries || w.offset < 0 || w.offset + w.num_values > entries)
    return reject();
  if (w.num_poses > 0 && (w.kind != kBlocks || w.chunk != 0 || w.num_poses * (d_ + 1) != w.cols)) return reject();
  if (!std::all_of(w.values.begin(), w.values.end(), [](double v) { return std::isfinite(v); })) return reject();
  std::uint64_t& boot = peer_boot_[static_cast<std::size_t>(w.robot)];
  if (boot == 0) boot = static_cast<std::uint64_t>(w.boot);
  if (static_cast<std::uint64_t>(w.boot) != boot) return reject();  // one incarnation per verification
  if (w.op < op_ - 1 || w.op > op_ + static_cast<std::int64_t>(kResentOps)) return;  // done, or implausibly far ahead
  Incoming& in = in_[{w.op, w.robot, w.kind}];
  if (in.chunks == 0) {
    in.chunks = w.chunks;
    in.rows = w.rows;
    in.cols = w.cols;
    in.have.assign(static_cast<std::size_t>(w.chunks), false);
    in.values.setZero(w.rows, w.cols);
  } else if (in.chunks != w.chunks || in.rows != w.rows || in.cols != w.cols) {
    return reject();
  }
  if (in.have[static_cast<std::size_t>(w.chunk)]) return;  // a re-send
  in.have[static_cast<std::size_t>(w.chunk)] = true;
  std::copy(w.values.begin(), w.values.end(), in.values.data() + w.offset);
  if (w.chunk == 0 && w.kind == kBlocks)
    in.pose_ids.assign(w.pose_ids.begin(), w.pose_ids.end());
  in.complete = std::all_of(in.have.begin(), in.have.end(), [](bool b) { return b; });
}

std::vector<std::pair<std::int64_t, std::int64_t>> LcmCertificateLink::Segments(const Matrix& values) const {
  // Runs of entries that hold a nonzero, gaps shorter than kMinZeroGap kept inside a run (a
  // datagram's header costs about as much), each run cut to at most max_values entries.
  constexpr std::int64_t kMinZeroGap = 64;
  constexpr std::size_t kMostSegments = 1000;  // beyond that, plain chunks are as cheap
  const std::int64_t total = values.size();
  const auto per_chunk = static_cast<std::int64_t>(std::max<std::size_t>(1, o_.max_values));
  const double* v = values.data();
  std::vector<std::pair<std::int64_t, std::int64_t>> runs;
  for (std::int64_t k = 0; k < total;) {
    if (v[k] == 0.0) {
      ++k;
      continue;
    }
    std::int64_t end = k + 1, zeros = 0;
    for (std::int64_t m = k + 1; m < total && zeros < kMinZeroGap; ++m) {
      if (v[m] == 0.0) {
        ++zeros;
      } else {
        zeros = 0;
        end = m + 1;
      }
    }
    runs.emplace_back(k, end);
    k = end;
  }
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  for (const auto& [begin, end] : runs)
    for (std::int64_t b = begin; b < end; b += per_chunk) out.emplace_back(b, std::min(end, b + per_chunk));
  if (out.size() > kMostSegments) {
    out.clear();
    for (std::int64_t b = 0; b < total; b += per_chunk) out.emplace_back(b, std::min(total, b + per_chunk));
  }
  if (out.empty()) out.emplace_back(0, 0);  // all zeros: one empty datagram says so
  return out;
}

void LcmCertificateLink::Publish(int kind, const Matrix& values, const std::vector<std::uint64_t>& pose_ids) {
  // Only the entries that hold nonzeros travel (a share of a team sum is mostly zeros outside
  // its own rows and its neighbours'); the receiver starts from zeros and copies each datagram
  // at its offset.
  const std::vector<std::pair<std::int64_t, std::int64_t>> segments = Segments(values);
  const int chunks = static_cast<int>(segments.size());
  for (int c = 0; c < chunks; ++c) {
    asapp_lcm::verify_t w;
    w.robot = o_.robot;
    w.num_robots = o_.num_robots;
    w.boot = static_cast<std::int64_t>(boot_);
    w.op = op_;
    w.kind = static_cast<std::int8_t>(kind);
    w.chunk = static_cast<std::int16_t>(c);
    w.chunks = static_cast<std::int16_t>(chunks);
    w.rows = static_cast<std::int32_t>(values.rows());
    w.cols = static_cast<std::int32_t>(values.cols());
    if (c == 0) w.pose_ids.assign(pose_ids.begin(), pose_ids.end());
    w.num_poses = static_cast<std::int32_t>(w.pose_ids.size());
    const auto [begin, end] = segments[static_cast<std::size_t>(c)];
    w.offset = static_cast<std::int32_t>(begin);
    w.values.assign(values.data() + begin, values.data() + end);
    w.num_values = static_cast<std::int32_t>(w.values.size());
    std::vector<std::uint8_t> datagram(static_cast<std::size_t>(w.getEncodedSize()));
    w.encode(datagram.data(), 0, static_cast<int>(datagram.size()));
    if (!o_.team_key.empty()) lcm_auth::Seal(o_.team_key, channel_, &datagram);
    lcm_->publish(channel_, datagram.data(), static_cast<unsigned int>(datagram.size()));
    ++messages_;
    bytes_ += datagram.size();
    sent_.back().push_back(std::move(datagram));
  }
}

template <typename Done>
void LcmCertificateLink::WaitFor(const Done& done, const std::string& what) {
  const double deadline = Clock() + o_.timeout;
  double period = o_.resend_period;
  double next_resend = Clock() + period;
  while (!done()) {
    const double now = Clock();
    if (now >= deadline)
      throw std::runtime_error(what + " did not arrive within " + std::to_string(o_.timeout) + " s (operation " +
                               std::to_string(op_) + ")");
    if (now >= next_resend) {
      Resend();
      period = std::min(2.0 * period, o_.max_resend_period);
      next_resend = now + period;
    }
    lcm_->handleTimeout(5);
  }
}

const LcmCertificateLink::Incoming* LcmCertificateLink::Complete(std::int64_t op, int robot, int kind) const {
  const auto it = in_.find({op, robot, kind});
  return it != in_.end() && it->second.complete ? &it->second : nullptr;
}

void LcmCertificateLink::NextOp() {
  ++op_;
  sent_.emplace_back();
  while (sent_.size() > kResentOps) sent_.erase(sent_.begin());
  in_.erase(in_.begin(), in_.lower_bound({op_ - 1, -1, -1}));
}

void LcmCertificateLink::Resend() {
  for (const auto& op : sent_)
    for (const auto& datagram : op) lcm_->publish(channel_, datagram.data(), static_cast<unsigned int>(datagram.size()));
}

void LcmCertificateLink::Exchange(const Matrix& V, Matrix* V_hat) {
  NextOp();
  const Index b = d_ + 1, k = V.rows();
  Matrix mine(k, b * static_cast<Index>(separator_slots_.size()));
  for (std::size_t s = 0; s < separator_slots_.size(); ++s)
    mine.middleCols(static_cast<Index>(s) * b, b) = V.middleCols(separator_slots_[s] * b, b);
  Publish(kBlocks, mine, separator_ids_);
  WaitFor(
      [&] {
        for (int n : view_.neighbours)
          if (Complete(op_, n, kBlocks) == nullptr) return false;
        return true;
      },
      "a neighbour's separator blocks");
  V_hat->resize(k, b * static_cast<Index>(neighbour_ids_.size()));
  for (std::size_t s = 0; s < neighbour_ids_.size(); ++s) {
    const Incoming& in = *Complete(op_, view_.neighbour_pose_owner[s], kBlocks);
    const auto it = std::find(in.pose_ids.begin(), in.pose_ids.end(), neighbour_ids_[s]);
    if (it == in.pose_ids.end() || in.rows != k)
      throw std::runtime_error("robot " + std::to_string(view_.neighbour_pose_owner[s]) +
                               "'s separator blocks lack pose " + std::to_string(neighbour_ids_[s]));
    V_hat->middleCols(static_cast<Index>(s) * b, b) =
        in.values.middleCols(static_cast<Index>(it - in.pose_ids.begin()) * b, b);
  }
}

void LcmCertificateLink::Reduce(int kind, Matrix* m) {
  NextOp();
  if (o_.robot != 0) {
    Publish(kind, *m, {});
    WaitFor([&] { return Complete(op_, 0, kResult) != nullptr; }, "robot 0's team sum");
    const Incoming& in = *Complete(op_, 0, kResult);
    if (in.rows != m->rows() || in.cols != m->cols()) throw std::runtime_error("robot 0's team sum has another shape");
    *m = in.values;
    return;
  }
  WaitFor(
      [&] {
        for (int robot = 1; robot < o_.num_robots; ++robot)
          if (Complete(op_, robot, kind) == nullptr) return false;
        return true;
      },
      "every robot's share of a team sum");
  Matrix total = *m;  // robot order: robot 0 first
  for (int robot = 1; robot < o_.num_robots; ++robot) {
    const Incoming& in = *Complete(op_, robot, kind);
    if (in.rows != m->rows() || in.cols != m->cols())
      throw std::runtime_error("robot " + std::to_string(robot) + "'s share has another shape");
    if (kind == kMaxShare) total = total.cwiseMax(in.values);
    else total += in.values;
  }
  *m = total;
  Publish(kResult, *m, {});
}

void LcmCertificateLink::Sum(Matrix* m) { Reduce(kSumShare, m); }

double LcmCertificateLink::Max(double value) {
  Matrix m(1, 1);
  m(0, 0) = value;
  Reduce(kMaxShare, &m);
  return m(0, 0);
}

}  // namespace asapp
