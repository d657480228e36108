// LcmTransport (see include/asapp/transport/lcm_transport.h; its options in lcm_options.cc):
// publishing, the receive path with fault injection, layout check, validation, incarnation-aware
// newest-wins and chunk reassembly.
#include "asapp/transport/lcm_transport.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include <lcm/lcm-cpp.hpp>

#include "asapp/common/logging.h"
#include "lcm_admission.h"
#include "lcm_auth.h"
#include "lcm_wire.h"

namespace asapp {

using lcm_admission::Verdict;
using lcm_wire::WireType;

class LcmTransport::Impl {
 public:
  Impl(const LcmTransportOptions& o, lcm::LCM* lcm, std::unique_ptr<lcm::LCM> owned)
      : o_(o), lcm_(lcm), owned_(std::move(owned)), start_(std::chrono::steady_clock::now()), rng_(o.seed * 2654435761ULL + 17) {
    boot_ = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
    self_base_.robot = o.robot;
    self_base_.num_robots = o.num_robots;
    self_base_.d = o.d;
    SetRank(o.r);
    peers_.resize(static_cast<std::size_t>(o.num_robots));
    boots_.resize(peers_.size());
    pending_status_.resize(peers_.size());
    hellos_.resize(peers_.size());
    for (int n : o.neighbours) Subscribe(LcmSeparatorChannel(o.team, n), WireType::kSeparators);
    Subscribe(LcmStatusChannel(o.team), WireType::kStatus);
    Subscribe(LcmHelloChannel(o.team), WireType::kHello);
    Subscribe(LcmTeamChannel(o.team), WireType::kTeam);
    Subscribe(LcmGatherChannel(o.team), WireType::kGather);
    if (o.receive_thread) thread_ = std::thread([this] { ReceiveLoop(); });
  }

  ~Impl() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    for (lcm::Subscription* s : subscriptions_) lcm_->unsubscribe(s);
  }

  double Now() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

  lcm_wire::Expect Self() const {
    lcm_wire::Expect e = self_base_;
    e.r = rank_.load();
    return e;
  }
  void SetRank(int r) {
    rank_.store(r);
    max_poses_.store(lcm_wire::PosesPerChunk(o_.max_message_bytes, o_.d, r));
  }

  template <typename T>
  void Publish(const std::string& channel, const T& msg) {
    std::lock_guard<std::mutex> lock(send_mutex_);
    buffer_.resize(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    if (!o_.team_key.empty()) lcm_auth::Seal(o_.team_key, channel, &buffer_);
    const auto size = static_cast<unsigned int>(buffer_.size());
    if (lcm_->publish(channel, buffer_.data(), size) == 0) {
      std::lock_guard<std::mutex> l(mutex_);
      ++counters_.messages_sent;
      counters_.bytes_sent += static_cast<std::uint64_t>(size);
    }
  }

  void PublishSeparators(const SeparatorMessage& m) {
    const double now = Now();
    if (o_.min_publish_interval > 0.0 && now - last_separator_send_ < o_.min_publish_interval) {
      held_separators_ = m;  // coalesced: the newest set leaves with a later Poll
      ++counters_coalesced_;
      return;
    }
    SendSeparators(m, now);
  }
  void FlushSeparators() {
    if (held_separators_) SendHeld(Now());
  }
  void SendHeld(double now) {
    const SeparatorMessage m = std::move(*held_separators_);  // out of the slot before it is emptied
    held_separators_.reset();
    SendSeparators(m, now);
  }
  void SendSeparators(const SeparatorMessage& m, double now) {
    last_separator_send_ = now;
    held_separators_.reset();  // a newer set supersedes the held one
    for (const auto& chunk : lcm_wire::EncodeSeparators(m, o_.num_robots, boot_, max_poses_))
      Publish(LcmSeparatorChannel(o_.team, o_.robot), chunk);
  }
  void PublishStatus(const StatusMessage& m) { Publish(LcmStatusChannel(o_.team), lcm_wire::EncodeStatus(m, o_.num_robots, boot_)); }
  void PublishHello(const LcmHello& h) { Publish(LcmHelloChannel(o_.team), lcm_wire::EncodeHello(h, Self(), boot_, ++hello_sequence_)); }
  void PublishTeam(const LcmTeamRecord& t) { Publish(LcmTeamChannel(o_.team), lcm_wire::EncodeTeam(t, Self(), boot_, ++team_sequence_)); }
  void PublishPoseSet(const LcmPoseSet& s) {
    for (const auto& chunk : lcm_wire::EncodePoseSet(s, Self(), boot_, max_poses_)) Publish(LcmGatherChannel(o_.team), chunk);
  }

  void Poll(MessageHandler& handler) {
    if (held_separators_) {
      const double now = Now();
      if (now - last_separator_send_ >= o_.min_publish_interval) SendHeld(now);
    }
    if (!o_.receive_thread) Drain(0);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      out_separators_.clear();
      for (auto& kv : pending_separators_) out_separators_.push_back(std::move(kv.second));
      pending_separators_.clear();
      out_status_.clear();
      for (auto& s : pending_status_)
        if (s) {
          out_status_.push_back(*s);
          s.reset();
        }
    }
    // Per sender, ascending receiver-side sequence: the cache keeps every chunk.
    std::sort(out_separators_.begin(), out_separators_.end(), [](const SeparatorMessage& a, const SeparatorMessage& b) {
      return a.robot != b.robot ? a.robot < b.robot : a.sequence < b.sequence;
    });
    for (const SeparatorMessage& m : out_separators_) handler.OnSeparators(m);
    for (const StatusMessage& m : out_status_) handler.OnStatus(m);
  }

  void Drain(int timeout_ms) {
    if (o_.receive_thread) {  // the thread drains; just wait
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return;
    }
    if (lcm_->handleTimeout(timeout_ms) <= 0) return;
    for (int k = 0; k < 10000 && lcm_->handleTimeout(0) > 0; ++k) {
    }
  }

  std::optional<LcmTeamRecord> LatestTeam() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return team_;
  }
  std::vector<LcmHello> Hellos() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<LcmHello> out;
    for (const auto& h : hellos_)
      if (h) out.push_back(*h);
    return out;
  }
  std::vector<LcmPoseSet> TakePoseSets() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<LcmPoseSet> out;
    out.swap(complete_sets_);
    return out;
  }
  LcmTransportCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    LcmTransportCounters c = counters_;
    c.coalesced = counters_coalesced_.load();
    if (!latencies_.empty()) {
      std::vector<double> v = latencies_;
      std::sort(v.begin(), v.end());
      c.latency_median_s = v[v.size() / 2];
      c.latency_p99_s = v[std::min(v.size() - 1, v.size() * 99 / 100)];
    }
    return c;
  }
  std::uint64_t boot() const { return boot_; }
  const LcmTransportOptions& options() const { return o_; }

 private:
  struct Peer {
    std::uint64_t boot = 0;
    std::vector<lcm_admission::SequenceGate> separator_seq;  // per chunk, newest wire sequence taken
    lcm_admission::SequenceGate status_seq, hello_seq, team_seq;
    std::uint64_t delivered_separators = 0, delivered_status = 0;
    // Pose-set reassembly of the newest gather sequence.
    std::int64_t gather_seq = -1;
    std::vector<std::optional<LcmPoseSet>> gather_parts;
    bool gather_complete = false;
    // Final sets by sequence: chunks and the time the last one came; sequences handed over.
    std::map<std::int64_t, std::pair<std::vector<std::optional<LcmPoseSet>>, double>> final_parts;
    std::set<std::int64_t> finals_done;
  };

  struct Raw {
    WireType type;
    std::vector<std::uint8_t> bytes;
  };

  void Subscribe(const std::string& channel, WireType type) {
    types_[channel] = type;
    // LCM subscribes by regular expression; team names have no regex metacharacters.
    subscriptions_.push_back(lcm_->subscribe(channel, &Impl::OnRaw, this));
  }

  void ReceiveLoop() {
    while (!stop_.load()) lcm_->handleTimeout(20);
  }

  void OnRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    const auto t = types_.find(channel);
    if (t == types_.end()) return;  // another endpoint's subscription on a shared instance
    const auto* data = static_cast<const std::uint8_t*>(rbuf->data);
    std::size_t size = rbuf->data_size;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.messages_received;
      counters_.bytes_received += size;
    }
    // A keyed team: nothing without the team's tag goes further (lcm_auth.h).
    if (!o_.team_key.empty() && !lcm_auth::Open(o_.team_key, channel, data, size, &size))
      return Count(&LcmTransportCounters::unauthenticated);
    Raw raw{t->second, std::vector<std::uint8_t>(data, data + size)};
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (o_.drop_rate > 0.0 && u(rng_) < o_.drop_rate) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.injected_drops;
      return;
    }
    const bool duplicate = o_.duplicate_rate > 0.0 && u(rng_) < o_.duplicate_rate;
    if (o_.reorder_rate > 0.0 && !held_ && u(rng_) < o_.reorder_rate) {
      held_ = std::move(raw);  // delivered after the next message
      return;
    }
    Process(raw);
    if (duplicate) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.injected_duplicates;
      }
      Process(raw);
    }
    if (held_) {
      Raw late = std::move(*held_);
      held_.reset();
      Process(late);
    }
  }

  void Process(const Raw& raw) {
    const void* data = raw.bytes.data();
    const int size = static_cast<int>(raw.bytes.size());
    if (!lcm_wire::CheckLayout(raw.type, data, raw.bytes.size())) return Count(&LcmTransportCounters::malformed);
    try {
      switch (raw.type) {
        case WireType::kSeparators: {
          asapp_lcm::separators_t w;
          if (w.decode(data, 0, size) != size) return Count(&LcmTransportCounters::malformed);
          return OnSeparators(w);
        }
        case WireType::kStatus: {
          asapp_lcm::status_t w;
          if (w.decode(data, 0, size) != size) return Count(&LcmTransportCounters::malformed);
          return OnStatus(w);
        }
        case WireType::kHello: {
          asapp_lcm::hello_t w;
          if (w.decode(data, 0, size) != size) return Count(&LcmTransportCounters::malformed);
          return OnHello(w);
        }
        case WireType::kTeam: {
          asapp_lcm::team_t w;
          if (w.decode(data, 0, size) != size) return Count(&LcmTransportCounters::malformed);
          return OnTeam(w);
        }
        case WireType::kGather: {
          asapp_lcm::gather_t w;
          if (w.decode(data, 0, size) != size) return Count(&LcmTransportCounters::malformed);
          return OnGather(w);
        }
        case WireType::kVerify:
          return;  // the verification's own link reads it (engine/lcm_certificate_link.h)
      }
    } catch (const std::exception&) {
      Count(&LcmTransportCounters::malformed);
    }
  }

  void Count(std::uint64_t LcmTransportCounters::*field) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++(counters_.*field);
  }

  void Reject(const char* kind, const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++counters_.rejected;
    if (counters_.rejected <= 5)
      Log(LogLevel::kSummary, "[lcm " + std::to_string(o_.robot) + "] rejected a " + kind + " message: " + why);
  }

  // Own message looped back, another process with our id, or a fresh incarnation: sorts the
  // message (under mutex_). False when it must be dropped.
  bool Admit(int robot, std::int64_t wire_boot) {
    const std::uint64_t b = static_cast<std::uint64_t>(wire_boot);
    if (robot == o_.robot) {
      if (b == boot_) {
        ++counters_.own;
      } else {
        if (++counters_.impostors == 1)
          Log(LogLevel::kSummary, "[lcm " + std::to_string(o_.robot) + "] another process also runs robot " +
                                      std::to_string(robot) + " in team '" + o_.team + "'; its messages are ignored");
      }
      return false;
    }
    Peer& p = peers_[static_cast<std::size_t>(robot)];
    switch (boots_[static_cast<std::size_t>(robot)].Admit(b, Now(), lcm_wire::SystemSeconds(), admission_)) {
      case Verdict::kAccept:
        if (p.boot == b) return true;
        break;  // the first boot heard of this robot
      case Verdict::kRestarted:
        Log(LogLevel::kSummary, "[lcm " + std::to_string(o_.robot) + "] robot " + std::to_string(robot) + " restarted");
        break;
      case Verdict::kStale:
        ++counters_.stale;  // a late message of an earlier incarnation
        return false;
      case Verdict::kUnconfirmed:
        ++counters_.unconfirmed;
        return false;
      case Verdict::kImplausible:
        ++counters_.implausible;
        return false;
    }
    const std::uint64_t delivered_sep = p.delivered_separators, delivered_status = p.delivered_status;
    p = Peer{};
    p.boot = b;
    p.delivered_separators = delivered_sep;
    p.delivered_status = delivered_status;
    return true;
  }

  /// Newest-wins with the admission bounds (under mutex_); false when the message must be dropped.
  bool TakeSequence(lcm_admission::SequenceGate& gate, std::int64_t sequence, std::uint64_t boot) {
    switch (gate.Take(sequence, boot, Now(), lcm_wire::SystemSeconds(), admission_)) {
      case Verdict::kAccept:
      case Verdict::kRestarted:
        return true;
      case Verdict::kImplausible:
        ++counters_.implausible;
        return false;
      default:
        ++counters_.stale;
        return false;
    }
  }

  void OnSeparators(const asapp_lcm::separators_t& w) {
    SeparatorMessage m;
    std::string why;
    if (!lcm_wire::ValidateSeparators(w, Self(), &m, &why)) return Reject("separator", why);
    const double now_sys = lcm_wire::SystemSeconds(), now = Now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Admit(w.robot, w.boot)) return;
    Peer& p = peers_[static_cast<std::size_t>(w.robot)];
    if (p.separator_seq.size() != static_cast<std::size_t>(w.chunks)) p.separator_seq.assign(static_cast<std::size_t>(w.chunks), {});
    if (!TakeSequence(p.separator_seq[static_cast<std::size_t>(w.chunk)], w.sequence, p.boot)) return;
    ++counters_.accepted;
    const double age = std::max(0.0, now_sys - w.send_time);
    if (latencies_.size() < kLatencySamples) {
      latencies_.push_back(age);
    } else {
      latencies_[latency_next_++ % kLatencySamples] = age;
    }
    m.send_time = now - age;
    m.sequence = ++p.delivered_separators;
    pending_separators_[{w.robot, w.chunk}] = std::move(m);
  }

  void OnStatus(const asapp_lcm::status_t& w) {
    StatusMessage m;
    std::string why;
    if (!lcm_wire::ValidateStatus(w, Self(), &m, &why)) return Reject("status", why);
    const double age = std::max(0.0, lcm_wire::SystemSeconds() - w.send_time), now = Now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Admit(w.robot, w.boot)) return;
    Peer& p = peers_[static_cast<std::size_t>(w.robot)];
    if (!TakeSequence(p.status_seq, w.sequence, p.boot)) return;
    ++counters_.accepted;
    m.send_time = now - age;
    m.sequence = ++p.delivered_status;
    pending_status_[static_cast<std::size_t>(w.robot)] = m;
  }

  void OnHello(const asapp_lcm::hello_t& w) {
    LcmHello h;
    std::string why;
    if (!lcm_wire::ValidateHello(w, Self(), &h, &why)) return Reject("hello", why);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Admit(w.robot, w.boot)) return;
    Peer& p = peers_[static_cast<std::size_t>(w.robot)];
    if (!TakeSequence(p.hello_seq, w.sequence, p.boot)) return;
    ++counters_.accepted;
    h.received_at = Now();
    hellos_[static_cast<std::size_t>(w.robot)] = h;
  }

  void OnTeam(const asapp_lcm::team_t& w) {
    LcmTeamRecord t;
    std::string why;
    if (!lcm_wire::ValidateTeam(w, Self(), &t, &why)) return Reject("team", why);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Admit(0, w.boot)) return;
    Peer& p = peers_[0];
    if (!TakeSequence(p.team_seq, w.sequence, p.boot)) return;
    ++counters_.accepted;
    team_ = std::move(t);
  }

  void OnGather(const asapp_lcm::gather_t& w) {
    LcmPoseSet part;
    int chunk = 0, chunks = 1;
    std::string why;
    if (!lcm_wire::ValidatePoseChunk(w, Self(), &part, &chunk, &chunks, &why)) return Reject("gather", why);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!Admit(w.robot, w.boot)) return;
    Peer& p = peers_[static_cast<std::size_t>(w.robot)];
    if (!lcm_admission::PlausibleGridSequence(w.sequence, lcm_wire::SystemSeconds(), admission_)) {
      ++counters_.implausible;
      return;
    }
    if (part.final) return OnFinalChunk(p, w.sequence, chunk, chunks, std::move(part));
    if (w.sequence < p.gather_seq || (w.sequence == p.gather_seq && p.gather_complete)) {
      ++counters_.stale;
      return;
    }
    if (w.sequence > p.gather_seq || p.gather_parts.size() != static_cast<std::size_t>(chunks)) {
      p.gather_seq = w.sequence;
      p.gather_parts.assign(static_cast<std::size_t>(chunks), std::nullopt);
      p.gather_complete = false;
    }
    ++counters_.accepted;
    p.gather_parts[static_cast<std::size_t>(chunk)] = std::move(part);
    if (!std::all_of(p.gather_parts.begin(), p.gather_parts.end(), [](const auto& x) { return x.has_value(); })) return;
    complete_sets_.push_back(Assemble(p.gather_parts));
    p.gather_complete = true;
    p.gather_parts.clear();
  }

  // Final sets are not newest-wins: a forger's higher sequences must not hide a robot's real set
  // (docs/SECURITY.md), so a few sequences are reassembled side by side, each complete one is
  // handed over once, and robot 0 judges them.
  void OnFinalChunk(Peer& p, std::int64_t sequence, int chunk, int chunks, LcmPoseSet part) {
    if (p.finals_done.count(sequence) != 0) {
      ++counters_.stale;  // a re-send of a set already handed over
      return;
    }
    auto& [parts, updated] = p.final_parts[sequence];
    if (parts.size() != static_cast<std::size_t>(chunks)) parts.assign(static_cast<std::size_t>(chunks), std::nullopt);
    updated = Now();
    ++counters_.accepted;
    parts[static_cast<std::size_t>(chunk)] = std::move(part);
    if (std::all_of(parts.begin(), parts.end(), [](const auto& x) { return x.has_value(); })) {
      complete_sets_.push_back(Assemble(parts));
      p.final_parts.erase(sequence);
      p.finals_done.insert(sequence);
      if (p.finals_done.size() > kFinalsRemembered) p.finals_done.erase(p.finals_done.begin());
      return;
    }
    if (p.final_parts.size() > kFinalsInProgress) {  // drop the one that has waited longest
      auto oldest = std::min_element(p.final_parts.begin(), p.final_parts.end(),
                                     [](const auto& a, const auto& b) { return a.second.second < b.second.second; });
      p.final_parts.erase(oldest);
    }
  }

  LcmPoseSet Assemble(const std::vector<std::optional<LcmPoseSet>>& parts) const {
    LcmPoseSet set = lcm_wire::AssemblePoseSet(parts, rank_.load(), o_.d);
    set.send_time = Now() - std::max(0.0, lcm_wire::SystemSeconds() - set.send_time);
    return set;
  }

  static constexpr std::size_t kFinalsInProgress = 8, kFinalsRemembered = 64;
  static constexpr std::size_t kLatencySamples = 8192;

  LcmTransportOptions o_;
  lcm::LCM* lcm_;
  std::unique_ptr<lcm::LCM> owned_;
  std::chrono::steady_clock::time_point start_;
  std::uint64_t boot_ = 0;
  lcm_wire::Expect self_base_;   // all but the rank
  std::atomic<int> rank_{0};     // the relaxation rank messages must have (SetRank)
  std::atomic<std::size_t> max_poses_{1};
  std::map<std::string, WireType> types_;
  std::vector<lcm::Subscription*> subscriptions_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mt19937_64 rng_;         // receive thread only
  std::optional<Raw> held_;     // receive thread only
  std::mutex send_mutex_;       // guards buffer_ and the sequences below
  std::vector<std::uint8_t> buffer_;
  std::uint64_t hello_sequence_ = 0, team_sequence_ = 0;

  mutable std::mutex mutex_;  // guards everything below
  std::vector<Peer> peers_;
  std::vector<lcm_admission::BootGate> boots_;  // which incarnation of each robot is believed
  lcm_admission::AdmissionOptions admission_;
  std::map<std::pair<int, int>, SeparatorMessage> pending_separators_;  // newest per (robot, chunk)
  std::vector<std::optional<StatusMessage>> pending_status_;
  std::optional<LcmTeamRecord> team_;
  std::vector<std::optional<LcmHello>> hellos_;
  std::vector<LcmPoseSet> complete_sets_;
  LcmTransportCounters counters_;
  std::vector<double> latencies_;
  std::size_t latency_next_ = 0;
  // Send-side coalescing (agent thread only; the count is read by counters()).
  std::optional<SeparatorMessage> held_separators_;
  double last_separator_send_ = -1e300;
  std::atomic<std::uint64_t> counters_coalesced_{0};
  // Poll's scratch (agent thread only).
  std::vector<SeparatorMessage> out_separators_;
  std::vector<StatusMessage> out_status_;
};

namespace {

std::string WithReceiveBuffer(const std::string& url, int size) {
  if (url.rfind("udpm://", 0) != 0 || url.find("recv_buf_size") != std::string::npos || size <= 0) return url;
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" + std::to_string(size);
}

}  // namespace

std::unique_ptr<LcmTransport> LcmTransport::Create(const LcmTransportOptions& options, std::string* error) {
  if (!options.IsValid(error)) return nullptr;
  const std::string url = WithReceiveBuffer(options.url, options.recv_buf_size);
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) {
    if (error)
      *error = "could not open LCM URL '" + options.url +
               "'; udpm:// needs a multicast route in this network namespace "
               "(e.g. ip route add 224.0.0.0/4 dev lo), see README.md \"LCM\"";
    return nullptr;
  }
  lcm::LCM* raw = lcm.get();
  return std::unique_ptr<LcmTransport>(new LcmTransport(std::make_unique<Impl>(options, raw, std::move(lcm))));
}

std::unique_ptr<LcmTransport> LcmTransport::CreateShared(const LcmTransportOptions& options, lcm::LCM* shared,
                                                         std::string* error) {
  if (!options.IsValid(error)) return nullptr;
  if (shared == nullptr || !shared->good() || options.receive_thread) {
    if (error) *error = "a shared LCM instance must be good and used without a receive thread";
    return nullptr;
  }
  return std::unique_ptr<LcmTransport>(new LcmTransport(std::make_unique<Impl>(options, shared, nullptr)));
}

LcmTransport::LcmTransport(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LcmTransport::~LcmTransport() = default;
void LcmTransport::PublishSeparators(const SeparatorMessage& m) { impl_->PublishSeparators(m); }
void LcmTransport::PublishStatus(const StatusMessage& m) { impl_->PublishStatus(m); }
void LcmTransport::Poll(MessageHandler& handler) { impl_->Poll(handler); }
double LcmTransport::Now() const { return impl_->Now(); }
void LcmTransport::PublishHello(const LcmHello& h) { impl_->PublishHello(h); }
void LcmTransport::PublishTeam(const LcmTeamRecord& t) { impl_->PublishTeam(t); }
void LcmTransport::PublishPoseSet(const LcmPoseSet& s) { impl_->PublishPoseSet(s); }
std::optional<LcmTeamRecord> LcmTransport::LatestTeam() const { return impl_->LatestTeam(); }
std::vector<LcmHello> LcmTransport::Hellos() const { return impl_->Hellos(); }
std::vector<LcmPoseSet> LcmTransport::TakePoseSets() { return impl_->TakePoseSets(); }
void LcmTransport::Drain(int timeout_ms) { impl_->Drain(timeout_ms); }
void LcmTransport::FlushSeparators() { impl_->FlushSeparators(); }
void LcmTransport::SetRank(int r) { impl_->SetRank(r); }
LcmTransportCounters LcmTransport::counters() const { return impl_->counters(); }
std::uint64_t LcmTransport::boot() const { return impl_->boot(); }
const LcmTransportOptions& LcmTransport::options() const { return impl_->options(); }

}  // namespace asapp
