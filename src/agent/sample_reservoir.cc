#include "asapp/agent/sample_reservoir.h"

#include <algorithm>
#include <cmath>

namespace asapp {

double SampleReservoir::Quantile(double q) const {
  if (samples_.empty()) return 0.0;
  std::vector<double> sorted = samples_;
  const std::size_t k = std::min(sorted.size() - 1, static_cast<std::size_t>(std::floor(q * static_cast<double>(sorted.size() - 1) + 0.5)));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
  return sorted[k];
}

}  // namespace asapp
