// Sync schedule arithmetic: exact edge times (no drift), the action order
// around each pulse, late-thread skipping, rate changes, and the slave's
// edge classification (gaps, glitches, jitter).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <random>

extern "C" {
#include "hal/sync_sched.h"
}

namespace {

constexpr uint64_t S = 1000000000ull;

TEST(SyncSched, EdgesExactAtAnyRate)
{
	struct Case {
		const char *legend;
		int fps;
		uint64_t k, offset_ns;
	} cases[] = {
		{"100 fps, pulse 1", 100, 1, 10000000},
		{"100 fps, one hour", 100, 360000, 3600 * S},
		{"30 fps, pulse 1 rounds down", 30, 1, 33333333},
		{"30 fps, pulse 3 is exact", 30, 3, 100000000},
		{"30 fps, one second exact", 30, 30, S},
		{"120 fps, a year: no drift", 120, 120ull * 86400 * 365, 86400ull * 365 * S},
		{"1000 fps, k*1e9 would overflow 64 bits", 1000, 20000000000ull, 20000000ull * S},
	};
	for (const auto &c : cases) {
		SCOPED_TRACE(c.legend);
		sync_sched s;
		ASSERT_EQ(sync_sched_init(&s, 5 * S, c.fps, 100, 10), 0);
		EXPECT_EQ(sync_sched_edge(&s, c.k), 5 * S + c.offset_ns);
	}
}

TEST(SyncSched, RejectsBadTiming)
{
	sync_sched s;
	EXPECT_EQ(sync_sched_init(&s, 0, 0, 2000, 100), -EINVAL);
	EXPECT_EQ(sync_sched_init(&s, 0, 1001, 200, 10), -EINVAL);
	EXPECT_EQ(sync_sched_init(&s, 0, 100, 0, 100), -EINVAL) << "no exposure";
	EXPECT_EQ(sync_sched_init(&s, 0, 100, 9900, 100), -EINVAL) << "lead + exposure = period";
	EXPECT_EQ(sync_sched_init(&s, 0, 100, 9899, 100), 0);
	EXPECT_EQ(sync_sched_init(&s, 0, 100, 2000, -1), -EINVAL);
}

TEST(SyncSched, ActionOrder)
{
	sync_sched s;
	const uint64_t t0 = 10 * S;
	ASSERT_EQ(sync_sched_init(&s, t0, 100, 2000, 100), 0);
	sync_slot slot;
	uint32_t missed = 0;
	sync_sched_next(&s, t0 - 1000000, 1, &slot, &missed);
	EXPECT_EQ(missed, 0u);
	EXPECT_EQ(slot.id, 0u);
	ASSERT_EQ(slot.nactions, 4);
	// strobe on 100 us before the edge, sync high, sync low after 100 us,
	// strobe off at the end of the 2 ms exposure.
	EXPECT_EQ(slot.actions[0].t_ns, t0 - 100000);
	EXPECT_EQ(slot.actions[0].line, SYNC_LINE_STROBE);
	EXPECT_EQ(slot.actions[0].value, 1);
	EXPECT_EQ(slot.actions[1].t_ns, t0);
	EXPECT_EQ(slot.actions[1].line, SYNC_LINE_SYNC);
	EXPECT_EQ(slot.actions[2].t_ns, t0 + 100000);
	EXPECT_EQ(slot.actions[2].value, 0);
	EXPECT_EQ(slot.actions[3].t_ns, t0 + 2000000);
	EXPECT_EQ(slot.actions[3].line, SYNC_LINE_STROBE);
	EXPECT_EQ(slot.actions[3].value, 0);

	// A 50 us exposure ends before the 100 us sync pulse does.
	ASSERT_EQ(sync_sched_init(&s, t0, 100, 50, 0), 0);
	sync_sched_next(&s, 0, 1, &slot, &missed);
	EXPECT_EQ(slot.actions[2].line, SYNC_LINE_STROBE);
	EXPECT_EQ(slot.actions[3].line, SYNC_LINE_SYNC);
	// Without a strobe line: sync high and low only, a 100 us pulse.
	ASSERT_EQ(sync_sched_init(&s, t0, 1000, 100, 0), 0);
	sync_sched_next(&s, 0, 0, &slot, &missed);
	ASSERT_EQ(slot.nactions, 2);
	EXPECT_EQ(slot.actions[0].line, SYNC_LINE_SYNC);
	EXPECT_EQ(slot.actions[1].t_ns - slot.actions[0].t_ns, 100000u);
}

TEST(SyncSched, LateThreadSkipsStalePulses)
{
	sync_sched s;
	const uint64_t t0 = 10 * S;
	ASSERT_EQ(sync_sched_init(&s, t0, 100, 2000, 100), 0);
	sync_slot slot;
	uint32_t missed = 0;
	// Woken 1 ns after pulse 5's edge: pulses 0..5 are gone; pulse 6's
	// strobe starts 9.9 ms later.
	sync_sched_next(&s, sync_sched_edge(&s, 5) + 1, 1, &slot, &missed);
	EXPECT_EQ(missed, 6u);
	EXPECT_EQ(slot.id, 6u);
	EXPECT_EQ(slot.edge_ns, t0 + 60000000);
	// Exactly at pulse 7's strobe-on time: it is still on time.
	sync_sched_next(&s, sync_sched_edge(&s, 7) - 100000, 1, &slot, &missed);
	EXPECT_EQ(slot.id, 7u);
	EXPECT_EQ(missed, 6u);
}

TEST(SyncSched, RateChangeKeepsNextPulse)
{
	sync_sched s;
	const uint64_t t0 = 10 * S;
	ASSERT_EQ(sync_sched_init(&s, t0, 100, 2000, 100), 0);
	sync_slot slot;
	uint32_t missed = 0;
	sync_sched_next(&s, 0, 1, &slot, &missed); // id 0 at t0
	ASSERT_EQ(sync_sched_set_fps(&s, 50), 0);
	sync_sched_next(&s, 0, 1, &slot, &missed);
	EXPECT_EQ(slot.id, 1u);
	EXPECT_EQ(slot.edge_ns, t0 + 10000000) << "the next pulse keeps its time";
	sync_sched_next(&s, 0, 1, &slot, &missed);
	EXPECT_EQ(slot.id, 2u);
	EXPECT_EQ(slot.edge_ns, t0 + 30000000) << "then 20 ms periods";
	EXPECT_EQ(sync_sched_set_fps(&s, 400), 0);
	EXPECT_EQ(sync_sched_set_fps(&s, 1000), -EINVAL) << "2.1 ms of strobe does not fit 1 ms";
	EXPECT_EQ(missed, 0u);
}

TEST(SyncEdges, Classification)
{
	sync_edges e;
	ASSERT_EQ(sync_edges_init(&e, 0), -EINVAL);
	ASSERT_EQ(sync_edges_init(&e, 100), 0);
	const uint64_t ms = 1000000;
	struct Step {
		const char *legend;
		uint64_t t_ns;
		int rc;
		uint32_t id, missed, glitches;
	} steps[] = {
		{"first edge", 1000 * ms, 1, 0, 0, 0},
		{"one period, 0.3 ms late", 1010 * ms + 300000, 1, 1, 0, 0},
		{"glitch 1 ms later", 1011 * ms + 300000, 0, 0, 0, 1},
		{"next edge, early by 0.3 ms", 1020 * ms, 1, 2, 0, 1},
		{"three periods later: 2 missed", 1050 * ms, 1, 5, 2, 1},
		{"an edge in the past", 1040 * ms, 0, 0, 2, 2},
		{"4.4 ms (under half a period)", 1054 * ms + 400000, 0, 0, 2, 3},
		{"1.4 periods is one period", 1064 * ms, 1, 6, 2, 3},
	};
	for (const auto &st : steps) {
		SCOPED_TRACE(st.legend);
		uint32_t id = 999;
		EXPECT_EQ(sync_edges_add(&e, st.t_ns, &id), st.rc);
		if (st.rc == 1) {
			EXPECT_EQ(id, st.id);
		}
		EXPECT_EQ(e.missed, st.missed);
		EXPECT_EQ(e.glitches, st.glitches);
	}
}

TEST(SyncEdges, JitteredStreamKeepsCount)
{
	// 10 s at 100 Hz with 1 ms RMS jitter (clamped to +-2 ms: consecutive gaps stay above half a period) and 2 %
	// dropped edges: every delivered edge's id must be its true index.
	std::mt19937_64 rng(7);
	std::normal_distribution<double> jitter(0.0, 1e6);
	std::bernoulli_distribution drop(0.02);
	sync_edges e;
	ASSERT_EQ(sync_edges_init(&e, 100), 0);
	uint32_t dropped = 0;
	for (uint32_t k = 0; k < 1000; k++) {
		if (k > 0 && drop(rng)) {
			dropped++;
			continue;
		}
		double j = jitter(rng);
		j = j > 2e6 ? 2e6 : (j < -2e6 ? -2e6 : j);
		uint64_t t = 5 * S + (uint64_t)k * 10000000 + (uint64_t)(4e6 + j);
		uint32_t id;
		ASSERT_EQ(sync_edges_add(&e, t, &id), 1) << "edge " << k;
		EXPECT_EQ(id, k);
	}
	EXPECT_EQ(e.missed, dropped);
	EXPECT_EQ(e.glitches, 0u);
}

} // namespace
