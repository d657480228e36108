#include "robust_flags.h"

#include <cmath>

#include "asapp/common/errors.h"

namespace asapp::cli {

void RegisterRobustFlags(CLI::App* cmd, RobustFlags* flags) {
  cmd->add_option("--robust", flags->robust, "Outlier rejection: none, or gnc-tls (GNC for truncated least squares)")
      ->check(CLI::IsMember({"none", "gnc-tls"}))
      ->capture_default_str();
  cmd->add_option_function<double>(
      "--gnc-threshold",
      [flags](double x) {
        flags->threshold_sq = x;
        flags->threshold_given = true;
      },
      "gnc-tls: squared residual threshold cbar^2 (> 0; default: the family-wise chi-square rule)");
  cmd->add_option_function<double>(
      "--gnc-mu-factor",
      [flags](double x) {
        flags->mu_factor = x;
        flags->mu_factor_given = true;
      },
      "gnc-tls: growth of mu per stage (> 1; default 1.4)");
  cmd->add_flag("--robust-odometry", flags->robust_odometry,
                "gnc-tls: reweight odometry edges too (default: they keep weight 1)");
}

void CheckRobustFlags(const RobustFlags& f, const std::string& command) {
  if (!f.enabled() && (f.threshold_given || f.mu_factor_given || f.robust_odometry))
    throw InvalidInput(command + ": --gnc-threshold, --gnc-mu-factor and --robust-odometry need --robust gnc-tls");
  if (f.threshold_given && (!(f.threshold_sq > 0.0) || !std::isfinite(f.threshold_sq)))
    throw InvalidInput(command + ": expected --gnc-threshold > 0 (a squared residual), found '" +
                       std::to_string(f.threshold_sq) + "'");
}

}  // namespace asapp::cli
