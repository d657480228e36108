#include "cli_common.h"

#include <cmath>
#include <iomanip>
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

}  // namespace asapp::cli
