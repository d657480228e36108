#include "lcm_admission.h"

#include <algorithm>

namespace asapp::lcm_admission {
namespace {

double BootSeconds(std::uint64_t boot) { return static_cast<double>(boot) * 1e-6; }

}  // namespace

bool PlausibleSequence(std::int64_t sequence, std::uint64_t boot, double system_now, const AdmissionOptions& o) {
  const double since_boot = std::max(0.0, system_now - BootSeconds(boot)) + o.clock_slack_s;
  return sequence >= 0 && static_cast<double>(sequence) <= static_cast<double>(o.sequence_slack) + o.max_rate_hz * since_boot;
}

bool PlausibleGridSequence(std::int64_t sequence, double system_now, const AdmissionOptions& o) {
  return sequence >= 0 && static_cast<double>(sequence) <= o.max_rate_hz * (system_now + o.clock_slack_s);
}

Verdict BootGate::Admit(std::uint64_t boot, double now, double system_now, const AdmissionOptions& o) {
  if (BootSeconds(boot) > system_now + o.clock_slack_s) return Verdict::kImplausible;
  if (boot == boot_) {
    last_heard_ = now;
    return Verdict::kAccept;
  }
  if (boot_ == 0) {  // first boot heard of this peer
    boot_ = boot;
    last_heard_ = now;
    return Verdict::kAccept;
  }
  if (boot < boot_ && now - last_heard_ <= o.silent_boot_s) return Verdict::kStale;
  if (boot != candidate_) {
    candidate_ = boot;
    candidate_count_ = 0;
  }
  if (++candidate_count_ < o.boot_confirmations) return Verdict::kUnconfirmed;
  boot_ = boot;
  last_heard_ = now;
  candidate_ = 0;
  candidate_count_ = 0;
  return Verdict::kRestarted;
}

Verdict SequenceGate::Take(std::int64_t sequence, std::uint64_t boot, double now, double system_now,
                           const AdmissionOptions& o) {
  if (sequence <= last_) return Verdict::kStale;
  if (!PlausibleSequence(sequence, boot, system_now, o)) return Verdict::kImplausible;
  if (last_ >= 0 && static_cast<double>(sequence - last_) >
                        static_cast<double>(o.sequence_slack) + o.max_rate_hz * std::max(0.0, now - time_))
    return Verdict::kImplausible;
  last_ = sequence;
  time_ = now;
  return Verdict::kAccept;
}

}  // namespace asapp::lcm_admission
