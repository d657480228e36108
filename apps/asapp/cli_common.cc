#include "cli_common.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <iostream>

namespace asapp::cli {

void PrintResult(const nlohmann::json& result, bool as_json) {
  if (as_json) {
    std::cout << result.dump(2) << std::endl;
    return;
  }
  for (const auto& [key, value] : result.items()) {
    std::cout << key << ": ";
    if (value.is_number_float()) {
      std::cout << std::setprecision(10) << value.get<double>();
    } else if (value.is_null()) {
      std::cout << "-";
    } else if (value.is_string()) {
      std::cout << value.get<std::string>();
    } else {
      std::cout << value.dump();
    }
    std::cout << '\n';
  }
  std::cout.flush();
}

nlohmann::json JsonNumber(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

std::string CalibrationHint(double calibrated_threshold_sq, double threshold_sq) {
  std::ostringstream os;
  os << std::setprecision(4) << "gnc-tls: hint: 10 x the 99th percentile of the kept closures' r^2 is "
     << calibrated_threshold_sq << ", below half the threshold " << threshold_sq
     << ": the information matrices look more conservative than the noise, and an outlier that fits within the "
        "threshold stays in; --gnc-calibrate runs GNC again at that value, which can also drop a true closure "
        "that strains the odometry (docs/DESIGN.md \"Outlier rejection (GNC-TLS)\", calibration)";
  return os.str();
}

}  // namespace asapp::cli
