#pragma once
// Sample statistics the reports share.
#include <vector>

namespace easyreg {

/// Linear-interpolated quantile (q in [0, 1]); 0 for an empty sample.
[[nodiscard]] double quantile(std::vector<double> v, double q);
[[nodiscard]] inline double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

}  // namespace easyreg
