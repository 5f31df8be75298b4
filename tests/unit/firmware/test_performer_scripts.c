/* test_performer_scripts.c - the sim performer's named scripts: each is
 * found by name, stays inside the booth, moves the way its name says
 * (held-out figures from the script definitions, not from the code's
 * constants), and the walk follows its cadence. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "capd_check.h"
#include "sim/performer.h"
#include "vision/markerset.h"

static int label(const struct markerset *ms, const char *l)
{
	for (int i = 0; i < ms->nmarkers; i++)
		if (!strcmp(ms->markers[i].label, l))
			return i;
	return -1;
}

int main(void)
{
	struct markerset ms;
	char err[256];
	if (markerset_load("data/markersets/booth13.json", &ms, err, sizeof(err))) {
		fprintf(stderr, "%s\n", err);
		return 1;
	}
	int lh = label(&ms, "lhand"), lf = label(&ms, "lfoot"), pa = label(&ms, "pelvis_a");
	CHECK_EQ(performer_script_find("perform"), PERFORMER_PERFORM, "perform");
	CHECK_EQ(performer_script_find("walk"), PERFORMER_WALK, "walk");
	CHECK_EQ(performer_script_find("moonwalk"), -1, "unknown name");
	CHECK_EQ(performer_script_find(NULL), -1, "NULL name");

	for (int s = 0; s < PERFORMER_SCRIPT_COUNT; s++) {
		const char *name = performer_script_name(s);
		double lo[3] = { 1e9, 1e9, 1e9 }, hi[3] = { -1e9, -1e9, -1e9 }, hz[2] = { 1e9, -1e9 }, yaw[2] = { 1e9, -1e9 };
		double px[2] = { 1e9, -1e9 };
		int inside = 1, finite = 1;
		CHECK(name && performer_script_find(name) == s, "script %d name round trip", s);
		for (double t = 0; t < 12.0; t += 0.01) {
			struct performer_frame f;
			CHECK(performer_eval_script(&ms, s, 1.8, t, 200, &f) == 0, "%s at %.2f", name, t);
			for (int m = 0; m < f.nmarkers; m++)
				for (int k = 0; k < 3; k++) {
					double v = f.markers[m].p[k];
					finite &= isfinite(v);
					if (v < lo[k]) lo[k] = v;
					if (v > hi[k]) hi[k] = v;
				}
			inside &= lo[1] > 0.0 && hi[1] < 2.1 && lo[0] > -1.2 && hi[0] < 1.2 && lo[2] > -1.2 && hi[2] < 1.2;
			/* hand forward reach in the body frame: z rotated by -yaw */
			double hzb = -sin(f.yaw) * (f.markers[lh].p[0] - f.pelvis[0]) + cos(f.yaw) * (f.markers[lh].p[2] - f.pelvis[2]);
			if (hzb < hz[0]) hz[0] = hzb;
			if (hzb > hz[1]) hz[1] = hzb;
			if (f.yaw < yaw[0]) yaw[0] = f.yaw;
			if (f.yaw > yaw[1]) yaw[1] = f.yaw;
			if (f.markers[pa].p[0] < px[0]) px[0] = f.markers[pa].p[0];
			if (f.markers[pa].p[0] > px[1]) px[1] = f.markers[pa].p[0];
		}
		CHECK(finite && inside, "%s: markers finite and inside the booth", name);
		switch (s) {
		case PERFORMER_IDLE:
			CHECK(hz[1] - hz[0] < 0.08 && px[1] - px[0] < 0.08, "idle stays within 8 cm (hand %.3f m, pelvis %.3f m)",
			      hz[1] - hz[0], px[1] - px[0]);
			break;
		case PERFORMER_PUNCHES:
			CHECK(hz[1] - hz[0] > 0.3, "punches reach forward %.2f m", hz[1] - hz[0]);
			break;
		case PERFORMER_TURN:
			CHECK(yaw[1] - yaw[0] > 2.4, "turn covers %.2f rad", yaw[1] - yaw[0]);
			break;
		case PERFORMER_DODGE:
			CHECK(px[1] - px[0] > 0.35, "dodge shifts the pelvis %.2f m sideways", px[1] - px[0]);
			break;
		case PERFORMER_STEP:
			CHECK(px[1] - px[0] > 0.45, "step travels %.2f m", px[1] - px[0]);
			break;
		case PERFORMER_DEMO:
			CHECK(hz[1] - hz[0] > 0.3, "demo punches reach forward %.2f m", hz[1] - hz[0]);
			break;
		}
	}
	/* The walk's cadence: the left foot lifts once per two steps. */
	static const double cadences[] = { 1.2, 1.8, 2.6 };
	for (size_t i = 0; i < sizeof(cadences) / sizeof(cadences[0]); i++) {
		int lifts = 0, up = 0;
		for (double t = 0; t < 20.0; t += 0.005) {
			struct performer_frame f;
			performer_eval_script(&ms, PERFORMER_WALK, cadences[i], t, 200, &f);
			int now_up = f.markers[lf].p[1] > 0.12;
			lifts += now_up && !up;
			up = now_up;
		}
		double want = cadences[i] / 2 * 20.0;
		CHECK(fabs(lifts - want) <= 1.0, "walk at %.1f steps/s: %d left-foot lifts in 20 s, want %.0f", cadences[i], lifts,
		      want);
	}
	/* The demo: still for its first 2 s (the host calibrates there), then
	 * the left foot lifts only in its walking part (3-8 s), about 4.5 times. */
	{
		double still = 0;
		int lifts = 0, up = 0, early = 0;
		struct performer_frame f0, f;
		performer_eval_script(&ms, PERFORMER_DEMO, 1.8, 0.0, 200, &f0);
		for (double t = 0; t < 13.0; t += 0.005) {
			performer_eval_script(&ms, PERFORMER_DEMO, 1.8, t, 200, &f);
			if (t < 2.0)
				for (int k = 0; k < 3; k++)
					still = fmax(still, fabs(f.markers[lh].p[k] - f0.markers[lh].p[k]));
			int now_up = f.markers[lf].p[1] > 0.12;
			lifts += now_up && !up;
			early += now_up && !up && (t < 2.8 || t > 8.2);
			up = now_up;
		}
		CHECK(still < 0.05, "demo: the hand stays within 5 cm for the first 2 s (%.3f m)", still);
		CHECK(lifts >= 3 && lifts <= 5 && early == 0, "demo: %d left-foot lifts, %d outside the walk", lifts, early);
	}
	struct performer_frame f;
	CHECK(performer_eval_script(&ms, PERFORMER_WALK, 0, 1.0, 200, &f) == -EINVAL, "cadence 0 refused");
	CHECK(performer_eval_script(&ms, 99, 1.8, 1.0, 200, &f) == -EINVAL, "bad script refused");
	CHECK_DONE();
}
