// solve/percentile.hpp - the p-quantile of a sample as the calibration uses
// it: the element at floor(p * (n - 1)) of the sorted values, no
// interpolation (a measured value, never one between two). 0 for no values.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace doppel::solve {

inline double percentileOf(std::vector<double> v, double p)
{
	if (v.empty())
		return 0.0;
	std::sort(v.begin(), v.end());
	size_t i = static_cast<size_t>(std::floor(p * static_cast<double>(v.size() - 1)));
	return v[std::min(i, v.size() - 1)];
}

} // namespace doppel::solve
