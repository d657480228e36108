// Admission of an LCM peer's messages: which incarnation (boot) of a robot is believed, and when
// a sequence number counts as the newest. Both rules hold with or without a team key, so that no
// single datagram (forged, corrupted or replayed) can lock a robot out or jump ahead of it:
//  - a boot in the future (beyond clock_slack_s of this host's clock) is refused;
//  - the first boot heard of a robot is taken at once; a newer one (a restart) only after
//    boot_confirmations messages carrying it; an older one only when the current boot has been
//    silent for silent_boot_s and it too is confirmed (a forged high boot cannot outlive the
//    real robot's next messages for long);
//  - per message kind, a sequence is the newest when it is above the last one taken and not
//    implausibly far: at most sequence_slack + max_rate_hz x (seconds since the last one taken),
//    and at most sequence_slack + max_rate_hz x (seconds since the sender's boot + clock slack).
// Private to the LCM transport; docs/SECURITY.md states what this does and does not protect.
#ifndef ASAPP_SRC_TRANSPORT_LCM_LCM_ADMISSION_H_
#define ASAPP_SRC_TRANSPORT_LCM_LCM_ADMISSION_H_

#include <cstdint>

namespace asapp::lcm_admission {

struct AdmissionOptions {
  int boot_confirmations = 3;       ///< Messages of a new boot before it replaces the current one.
  double silent_boot_s = 2.0;       ///< The current boot silent this long: an older one may return.
  double clock_slack_s = 600.0;     ///< Hosts' clocks may disagree by this much.
  double max_rate_hz = 1e6;         ///< Fastest publication rate of one message kind (an update per microsecond).
  std::int64_t sequence_slack = 1000;
};

enum class Verdict {
  kAccept,       ///< Take it.
  kRestarted,    ///< Take it: a new boot was confirmed (reset what is kept of the old one).
  kStale,        ///< Older or repeated.
  kUnconfirmed,  ///< A boot change waiting for its confirmations.
  kImplausible,  ///< A boot in the future or a sequence beyond the bounds.
};

/// The absolute bound alone: `sequence` is possible for a sender that booted at `boot`.
bool PlausibleSequence(std::int64_t sequence, std::uint64_t boot, double system_now, const AdmissionOptions& o);
/// Pose sets are numbered on a grid of the system clock (trace snapshots): at most max_rate_hz x
/// (seconds since the epoch + clock slack).
bool PlausibleGridSequence(std::int64_t sequence, double system_now, const AdmissionOptions& o);

/// Which boot of one peer is believed (file comment). `now`: the receiver's clock in seconds;
/// `system_now`: seconds since the epoch (boots are microseconds since the epoch).
class BootGate {
 public:
  Verdict Admit(std::uint64_t boot, double now, double system_now, const AdmissionOptions& o);
  std::uint64_t boot() const { return boot_; }

 private:
  std::uint64_t boot_ = 0;
  double last_heard_ = 0.0;
  std::uint64_t candidate_ = 0;
  int candidate_count_ = 0;
};

/// Newest-wins for one message kind of one peer's current boot (file comment).
class SequenceGate {
 public:
  Verdict Take(std::int64_t sequence, std::uint64_t boot, double now, double system_now, const AdmissionOptions& o);
  std::int64_t last() const { return last_; }

 private:
  std::int64_t last_ = -1;
  double time_ = 0.0;
};

}  // namespace asapp::lcm_admission

#endif  // ASAPP_SRC_TRANSPORT_LCM_LCM_ADMISSION_H_
