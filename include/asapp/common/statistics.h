// Small summary statistics for benchmarks and reports.
#ifndef ASAPP_COMMON_STATISTICS_H_
#define ASAPP_COMMON_STATISTICS_H_

#include <vector>

namespace asapp {

/// The median of `values` (mean of the two middle ones for an even count); NaN when empty.
double Median(std::vector<double> values);

}  // namespace asapp

#endif  // ASAPP_COMMON_STATISTICS_H_
