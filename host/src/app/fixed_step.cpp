#include "app/fixed_step.hpp"

#include <stdexcept>

namespace doppel::app {

FixedStepClock::FixedStepClock(int64_t periodNs, int64_t startNs, int maxCatchUp)
	: period_(periodNs), next_(startNs), maxCatchUp_(maxCatchUp)
{
	if (periodNs <= 0 || maxCatchUp < 1)
		throw std::invalid_argument("FixedStepClock: period must be > 0 and maxCatchUp >= 1");
}

int FixedStepClock::due(int64_t nowNs)
{
	if (nowNs < next_)
		return 0;
	const int64_t late = (nowNs - next_) / period_ + 1; // ticks due, this one included
	int n = late > maxCatchUp_ ? maxCatchUp_ : static_cast<int>(late);
	skipped_ += static_cast<uint64_t>(late - n);
	ticks_ += static_cast<uint64_t>(n);
	next_ += late * period_;
	return n;
}

} // namespace doppel::app
