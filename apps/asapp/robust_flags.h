// The outlier-rejection flags shared by `asapp certify` and `asapp solve` (docs/INTERFACES.md):
// --robust none|gnc-tls, --gnc-threshold, --gnc-mu-factor, --robust-odometry.
#ifndef ASAPP_APPS_ROBUST_FLAGS_H_
#define ASAPP_APPS_ROBUST_FLAGS_H_

#include <CLI/CLI.hpp>
#include <string>

namespace asapp::cli {

/// The flags as given.
struct RobustFlags {
  std::string robust = "none";
  double threshold_sq = 0.0;  // 0: not given (the chi-square rule)
  bool threshold_given = false;
  double mu_factor = 1.4;
  bool mu_factor_given = false;
  bool robust_odometry = false;

  bool enabled() const { return robust == "gnc-tls"; }
};

/// Adds the four flags to `cmd`; `flags` must outlive it.
void RegisterRobustFlags(CLI::App* cmd, RobustFlags* flags);

/// Throws InvalidInput, naming `command`, for a GNC flag without --robust gnc-tls or a threshold
/// that is not a positive finite number. The mu factor is range-checked by the caller's options.
void CheckRobustFlags(const RobustFlags& flags, const std::string& command);

}  // namespace asapp::cli

#endif  // ASAPP_APPS_ROBUST_FLAGS_H_
