// RobotReport <-> doubles (see robot_report_codec.h).
#include "robot_report_codec.h"

#include <cmath>
#include <limits>
#include <type_traits>

namespace asapp {
namespace {

constexpr double kMaxExact = 9007199254740992.0;  // 2^53
constexpr int kTerminationCodes = 5;              // TerminationReason's values

/// A non-negative value that may be unknown (+inf: a local gradnorm before the robot's first
/// update); travels as -1 when unknown.
template <class D>
struct MaybeUnknown {
  D& value;
};

/// Calls `f` on every field of `r` in wire order. R is RobotReport or const RobotReport.
template <class R, class F>
void ForEachReportField(R& r, F&& f) {
  f(r.updates);
  f(r.messages_sent);
  f(r.messages_received);
  f(r.messages_rejected);
  f(r.bytes_sent);
  f(r.bytes_received);
  f(r.init_messages_sent);
  f(r.staleness_updates_median);
  f(r.staleness_updates_p99);
  f(r.staleness_s_median);
  f(r.staleness_s_p99);
  f(MaybeUnknown<std::remove_reference_t<decltype((r.final_local_gradnorm))>>{r.final_local_gradnorm});
  f(r.termination);
  f(r.seconds_factorize);
  f(r.start_time);
  f(r.end_time);
  f(r.ready_time);
  f(r.first_update_time);
  f(r.own_poses);
  f(r.gnc_stage);
  f(r.gnc_settled);
  f(r.gnc_refactorizations);
  f(r.gnc_refactorize_seconds);
  f(r.gnc_threshold_sq);
}

struct Encoder {
  std::vector<double>* out;
  void operator()(std::uint64_t v) const { out->push_back(static_cast<double>(v)); }
  void operator()(double v) const { out->push_back(v); }
  void operator()(TerminationReason v) const { out->push_back(static_cast<double>(static_cast<int>(v))); }
  void operator()(const std::optional<double>& v) const { out->push_back(v ? *v : -1.0); }
  void operator()(const MaybeUnknown<const double>& v) const {
    out->push_back(std::isfinite(v.value) && v.value >= 0.0 ? v.value : -1.0);
  }
};

struct Decoder {
  const double* next;
  std::string* why;
  bool ok = true;
  double Take(const char* what) {
    const double v = *next++;
    if (ok && !std::isfinite(v)) {
      ok = false;
      if (why) *why = std::string("non-finite ") + what;
    }
    return v;
  }
  void operator()(std::uint64_t& v) {
    const double x = Take("count");
    if (ok && !(x >= 0.0 && x <= kMaxExact && x == std::floor(x))) {
      ok = false;
      if (why) *why = "a count that is not a non-negative integer";
    }
    v = ok ? static_cast<std::uint64_t>(x) : 0;
  }
  void operator()(double& v) { v = Take("value"); }
  void operator()(TerminationReason& v) {
    const double x = Take("termination code");
    if (ok && !(x >= 0.0 && x < kTerminationCodes && x == std::floor(x))) {
      ok = false;
      if (why) *why = "bad termination code";
    }
    v = ok ? static_cast<TerminationReason>(static_cast<int>(x)) : TerminationReason::kFailed;
  }
  void operator()(std::optional<double>& v) {
    const double x = Take("time");
    v.reset();
    if (ok && x >= 0.0) v = x;
  }
  void operator()(const MaybeUnknown<double>& v) {
    const double x = Take("local gradnorm");
    v.value = x >= 0.0 ? x : std::numeric_limits<double>::infinity();
  }
};

}  // namespace

std::size_t RobotReportSize() {
  std::size_t n = 0;
  const RobotReport r;
  ForEachReportField(r, [&n](const auto&) { ++n; });
  return n;
}

std::vector<double> EncodeRobotReport(const RobotReport& report) {
  std::vector<double> out;
  out.reserve(RobotReportSize());
  ForEachReportField(report, Encoder{&out});
  return out;
}

bool DecodeRobotReport(const double* values, std::size_t size, RobotReport* report, std::string* why) {
  if (size != RobotReportSize()) {
    if (why) *why = "a report of " + std::to_string(size) + " numbers, expected " + std::to_string(RobotReportSize());
    return false;
  }
  Decoder decoder{values, why};
  ForEachReportField(*report, [&decoder](auto&& field) { decoder(field); });
  return decoder.ok;
}

}  // namespace asapp
