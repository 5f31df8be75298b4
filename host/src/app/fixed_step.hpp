// app/fixed_step.hpp - the step thread's clock: ticks every period on a
// monotonic clock, catching up after a late wake-up by at most maxCatchUp
// ticks and skipping (and counting) the rest, so a stall is not followed by
// a burst that stalls again. Pure: the caller passes the time.
#pragma once

#include <cstdint>

namespace doppel::app {

class FixedStepClock {
public:
	// periodNs > 0; the first tick is due at startNs. maxCatchUp >= 1.
	FixedStepClock(int64_t periodNs, int64_t startNs, int maxCatchUp = 4);

	// Ticks due at nowNs (0 when the next is still ahead), at most
	// maxCatchUp; the schedule moves past them. Older due ticks beyond
	// maxCatchUp are skipped and counted.
	int due(int64_t nowNs);
	// When the next tick is due.
	int64_t nextNs() const { return next_; }
	int64_t periodNs() const { return period_; }
	uint64_t ticks() const { return ticks_; }
	uint64_t skipped() const { return skipped_; }

private:
	int64_t period_;
	int64_t next_;
	int maxCatchUp_;
	uint64_t ticks_ = 0, skipped_ = 0;
};

} // namespace doppel::app
