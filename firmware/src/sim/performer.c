/* performer.c - scripted booth13 performer (see performer.h). */
#include "sim/performer.h"

#include <errno.h>
#include <math.h>
#include <string.h>

#define PI 3.141592653589793
#define TAU (2 * PI)

/* Rotation about +Y by yaw, then about the body's x by pitch (lean). */
static void rot_yaw_pitch(double yaw, double pitch, double R[9])
{
	double cy = cos(yaw), sy = sin(yaw), cp = cos(pitch), sp = sin(pitch);
	/* R = Ry(yaw) * Rx(pitch) */
	R[0] = cy;  R[1] = sy * sp;  R[2] = sy * cp;
	R[3] = 0;   R[4] = cp;       R[5] = -sp;
	R[6] = -sy; R[7] = cy * sp;  R[8] = cy * cp;
}

static void apply(const double R[9], const double o[3], const double v[3], double out[3])
{
	for (int i = 0; i < 3; i++)
		out[i] = o[i] + R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

/* Smooth 0 -> 1 -> 0 crossing episodes: start every 6 s from 3 s, 0.8 s
 * ramps, 1.5 s held. */
static double crossing_at(double t)
{
	double u;
	if (t < 3.0)
		return 0;
	u = fmod(t - 3.0, 6.0);
	if (u < 0.8)
		return 0.5 - 0.5 * cos(PI * u / 0.8);
	if (u < 2.3)
		return 1.0;
	if (u < 3.1)
		return 0.5 + 0.5 * cos(PI * (u - 2.3) / 0.8);
	return 0;
}

static int find_label(const struct markerset *ms, const char *label)
{
	for (int i = 0; i < ms->nmarkers; i++)
		if (!strcmp(ms->markers[i].label, label))
			return i;
	return -1;
}

static int find_cluster(const struct markerset *ms, const char *seg)
{
	for (int i = 0; i < ms->nclusters; i++)
		if (!strcmp(ms->clusters[i].segment, seg))
			return i;
	return -1;
}

/* One instant of a script: where the body parts are, before the markers
 * and occluders are placed on them. Yaws are absolute (about +Y); hand and
 * foot positions are in the pelvis-yaw frame on the floor below the pelvis. */
struct pose {
	double yaw, pitch_p, yaw_c, pitch_c, yaw_h, pitch_h;
	double pelvis[3];
	double hand[2][3], foot[2][3];
	double crossing;
};

/* The 60 s performance of the labelling test (kept exactly: its events and
 * test figures are tied to it). */
static void pose_perform(double t, struct pose *q)
{
	double c, *local;
	q->yaw = 0.61 * sin(TAU * t / 13.0) * (0.6 + 0.4 * sin(TAU * t / 29.0));
	q->pelvis[0] = 0.22 * sin(TAU * t / 17.0);
	q->pelvis[1] = 0.95 + 0.02 * sin(TAU * t / 0.9);
	q->pelvis[2] = 0.15 * sin(2 * TAU * t / 17.0);
	q->pitch_p = 0.05 * sin(TAU * t / 7.0);
	q->yaw_c = q->yaw + 0.1 * sin(TAU * t / 5.0);
	q->pitch_c = 0.12 + 0.1 * sin(TAU * t / 4.0);
	q->yaw_h = q->yaw + 0.4 * sin(TAU * t / 3.7);
	q->pitch_h = 0.15 * sin(TAU * t / 2.9);
	c = q->crossing = crossing_at(t);
	local = q->hand[0];
	local[0] = 0.32 - 0.60 * c + 0.06 * sin(TAU * t / 1.4);
	local[1] = 1.05 + 0.10 * c + 0.08 * sin(TAU * t / 1.1);
	local[2] = 0.30 + 0.05 * c + 0.05 * cos(TAU * t / 1.4);
	local = q->hand[1];
	local[0] = -0.32 + 0.60 * c + 0.06 * sin(TAU * t / 1.7 + 1);
	local[1] = 1.00 - 0.08 * c + 0.08 * sin(TAU * t / 1.3 + 2);
	local[2] = 0.26 - 0.05 * c + 0.05 * cos(TAU * t / 1.7);
	for (int s = 0; s < 2; s++) {
		double lift = sin(TAU * t / 1.2 + s * PI);
		q->foot[s][0] = s ? -0.12 : 0.12;
		q->foot[s][1] = 0.07 + (lift > 0 ? 0.12 * lift : 0);
		q->foot[s][2] = 0.10;
	}
}

static double bump(double u, double len)
{
	/* 0 -> 1 -> 0 over [0, len], raised cosine */
	return u < 0 || u > len ? 0 : 0.5 - 0.5 * cos(TAU * u / len);
}

static void set3(double v[3], double x, double y, double z)
{
	v[0] = x;
	v[1] = y;
	v[2] = z;
}

/* Standing still: breathing, a slight sway, arms relaxed at the sides. */
static void pose_idle(double t, struct pose *q)
{
	memset(q, 0, sizeof(*q));
	q->yaw = 0.05 * sin(TAU * t / 11.0);
	set3(q->pelvis, 0.02 * sin(TAU * t / 7.0), 0.95 + 0.004 * sin(TAU * t / 4.0), 0.01 * sin(TAU * t / 9.0));
	q->pitch_p = 0.01 * sin(TAU * t / 6.0);
	q->yaw_c = q->yaw;
	q->pitch_c = 0.04 + 0.01 * sin(TAU * t / 4.0);
	q->yaw_h = q->yaw + 0.15 * sin(TAU * t / 9.0);
	q->pitch_h = 0.03 * sin(TAU * t / 5.0);
	set3(q->hand[0], 0.27, 0.82 + 0.01 * sin(TAU * t / 4.0), 0.06);
	set3(q->hand[1], -0.27, 0.82 + 0.01 * sin(TAU * t / 4.0 + 1), 0.06);
	set3(q->foot[0], 0.12, 0.07, 0.10);
	set3(q->foot[1], -0.12, 0.07, 0.10);
}

/* Guard up, alternating straight punches every 0.8 s, the chest twisting
 * into each. */
static void pose_punches(double t, struct pose *q)
{
	double u = fmod(t, 1.6);
	double pl = bump(u - 0.2, 0.4), pr = bump(u - 1.0, 0.4);
	memset(q, 0, sizeof(*q));
	q->yaw = 0.1 * sin(TAU * t / 5.0);
	set3(q->pelvis, 0.03 * sin(TAU * t / 3.0), 0.93 + 0.01 * sin(TAU * t / 0.8), 0.02 * (pl + pr));
	q->pitch_p = 0.03;
	q->yaw_c = q->yaw + 0.25 * (pr - pl);
	q->pitch_c = 0.10;
	q->yaw_h = q->yaw_c * 0.5;
	q->pitch_h = 0.08;
	set3(q->hand[0], 0.17 - 0.07 * pl, 1.28 + 0.05 * pl, 0.28 + 0.40 * pl);
	set3(q->hand[1], -0.17 + 0.07 * pr, 1.28 + 0.05 * pr, 0.28 + 0.40 * pr);
	set3(q->foot[0], 0.16, 0.07, 0.22);
	set3(q->foot[1], -0.14, 0.07, -0.08);
}

/* Walking in place at cadence steps per second: feet lift in turn, arms
 * swing against them, the pelvis bobs once per step. */
static void pose_walk(double t, double cadence, struct pose *q)
{
	double ph = PI * cadence * t; /* one foot's cycle = two steps */
	memset(q, 0, sizeof(*q));
	q->yaw = 0.06 * sin(ph);
	set3(q->pelvis, 0.025 * sin(ph), 0.95 + 0.015 * cos(2 * ph), 0.0);
	q->pitch_p = 0.02;
	q->yaw_c = -0.05 * sin(ph);
	q->pitch_c = 0.05;
	q->yaw_h = 0.0;
	q->pitch_h = 0.02 * sin(2 * ph);
	set3(q->hand[0], 0.26, 0.90 + 0.03 * fabs(sin(ph)), 0.10 - 0.16 * sin(ph));
	set3(q->hand[1], -0.26, 0.90 + 0.03 * fabs(sin(ph)), 0.10 + 0.16 * sin(ph));
	for (int s = 0; s < 2; s++) {
		double lift = sin(ph + s * PI);
		set3(q->foot[s], s ? -0.12 : 0.12, 0.07 + (lift > 0 ? 0.16 * lift : 0), 0.10 + (lift > 0 ? 0.05 * lift : 0));
	}
}

/* Turning on the spot to +-80 degrees and back over 8 s, stepping round. */
static void pose_turn(double t, struct pose *q)
{
	memset(q, 0, sizeof(*q));
	q->yaw = 1.40 * sin(TAU * t / 8.0);
	set3(q->pelvis, 0.0, 0.95 + 0.01 * sin(TAU * t / 0.8), 0.0);
	q->pitch_p = 0.02;
	q->yaw_c = q->yaw + 0.15 * cos(TAU * t / 8.0);
	q->pitch_c = 0.06;
	q->yaw_h = q->yaw + 0.30 * cos(TAU * t / 8.0);
	q->pitch_h = 0.0;
	set3(q->hand[0], 0.25, 1.00, 0.20);
	set3(q->hand[1], -0.25, 1.00, 0.20);
	for (int s = 0; s < 2; s++) {
		double lift = sin(TAU * t / 0.8 + s * PI);
		set3(q->foot[s], s ? -0.12 : 0.12, 0.07 + (lift > 0 ? 0.08 * lift : 0), 0.10);
	}
}

/* A dodge every 3 s, alternately left and right: the body shifts 25 cm
 * sideways and ducks 15 cm, leaning into it, hands in guard. */
static void pose_dodge(double t, struct pose *q)
{
	double u = fmod(t, 3.0), side = fmod(t, 6.0) < 3.0 ? 1.0 : -1.0;
	double d = bump(u - 1.0, 1.0);
	memset(q, 0, sizeof(*q));
	q->yaw = 0.05 * sin(TAU * t / 7.0);
	set3(q->pelvis, 0.25 * side * d, 0.95 - 0.15 * d, -0.03 * d);
	q->pitch_p = 0.10 * d;
	q->yaw_c = q->yaw - 0.15 * side * d;
	q->pitch_c = 0.08 + 0.25 * d;
	q->yaw_h = q->yaw_c;
	q->pitch_h = 0.1 * d;
	set3(q->hand[0], 0.16, 1.25 - 0.15 * d, 0.26);
	set3(q->hand[1], -0.16, 1.25 - 0.15 * d, 0.26);
	set3(q->foot[0], 0.18 - 0.25 * side * d * 0.4, 0.07, 0.10);
	set3(q->foot[1], -0.18 - 0.25 * side * d * 0.4, 0.07, 0.10);
}

/* Stepping around the capture area: the pelvis walks a 0.6 x 0.5 m loop in
 * 10 s, facing roughly where it goes, stepping at 1.6 Hz. */
static void pose_step(double t, struct pose *q)
{
	double a = TAU * t / 10.0;
	memset(q, 0, sizeof(*q));
	set3(q->pelvis, 0.30 * sin(a), 0.95 + 0.012 * cos(TAU * 1.6 * t), 0.25 * sin(2 * a) * 0.5);
	q->yaw = 0.5 * sin(a + 0.5);
	q->pitch_p = 0.03;
	q->yaw_c = q->yaw;
	q->pitch_c = 0.06;
	q->yaw_h = q->yaw + 0.2 * sin(TAU * t / 4.0);
	q->pitch_h = 0.0;
	set3(q->hand[0], 0.27, 0.95, 0.12 - 0.10 * sin(PI * 1.6 * t));
	set3(q->hand[1], -0.27, 0.95, 0.12 + 0.10 * sin(PI * 1.6 * t));
	for (int s = 0; s < 2; s++) {
		double lift = sin(PI * 1.6 * t + s * PI);
		set3(q->foot[s], s ? -0.12 : 0.12, 0.07 + (lift > 0 ? 0.10 * lift : 0), 0.10);
	}
}

static double lerp(double a, double b, double w)
{
	return a + (b - a) * w;
}

static void pose_blend(const struct pose *a, const struct pose *b, double w, struct pose *q)
{
	q->yaw = lerp(a->yaw, b->yaw, w);
	q->pitch_p = lerp(a->pitch_p, b->pitch_p, w);
	q->yaw_c = lerp(a->yaw_c, b->yaw_c, w);
	q->pitch_c = lerp(a->pitch_c, b->pitch_c, w);
	q->yaw_h = lerp(a->yaw_h, b->yaw_h, w);
	q->pitch_h = lerp(a->pitch_h, b->pitch_h, w);
	q->crossing = lerp(a->crossing, b->crossing, w);
	for (int k = 0; k < 3; k++) {
		q->pelvis[k] = lerp(a->pelvis[k], b->pelvis[k], w);
		for (int s = 0; s < 2; s++) {
			q->hand[s][k] = lerp(a->hand[s][k], b->hand[s][k], w);
			q->foot[s][k] = lerp(a->foot[s][k], b->foot[s][k], w);
		}
	}
}

/* The demo's 13 s, repeating: stand still (0-3 s: the host's quick-start
 * calibration takes the first 2 s), walk in place at 1.8 steps/s (3-8 s),
 * punch (8-11.5 s), stand (11.5-13 s); 0.4 s blends between the parts. */
#define DEMO_PERIOD 13.0
static void demo_part(int part, double t, struct pose *q)
{
	switch (part) {
	case 1: pose_punches(t, q); break;
	case 2: pose_walk(t, 1.8, q); break;
	default:
		/* Standing as idle, in a slightly staggered stance: with the feet
		 * side by side the labeller loses the left foot behind its leg. */
		pose_idle(t, q);
		set3(q->foot[0], 0.15, 0.07, 0.18);
		set3(q->foot[1], -0.13, 0.07, 0.0);
		break;
	}
}

static void pose_demo(double t, struct pose *q)
{
	static const double starts[4] = { 0.0, 3.0, 8.0, 11.5 };
	static const int parts[4] = { 0, 2, 1, 0 };
	const double half = 0.2;
	double u = fmod(t, DEMO_PERIOD);
	int i = 3;
	while (i > 0 && u < starts[i])
		i--;
	demo_part(parts[i], u, q);
	/* Blend across the nearest boundary (the loop's own start stays still:
	 * idle on both sides). */
	for (int b = 1; b < 4; b++) {
		double d = u - starts[b];
		if (d > -half && d < half) {
			struct pose before, after;
			double w = (d + half) / (2 * half);
			demo_part(parts[b - 1], u, &before);
			demo_part(parts[b], u, &after);
			pose_blend(&before, &after, w * w * (3 - 2 * w), q);
		}
	}
}

static const char *const script_names[PERFORMER_SCRIPT_COUNT] = {
	"perform", "idle", "punches", "walk", "turn", "dodge", "step", "demo",
};

int performer_script_find(const char *name)
{
	for (int i = 0; name && i < PERFORMER_SCRIPT_COUNT; i++)
		if (!strcmp(script_names[i], name))
			return i;
	return -1;
}

const char *performer_script_name(int script)
{
	return script >= 0 && script < PERFORMER_SCRIPT_COUNT ? script_names[script] : NULL;
}

const char *performer_script_names(void)
{
	return "perform, idle, punches, walk, turn, dodge, step, demo";
}

int performer_eval(const struct markerset *ms, double t, double peak, struct performer_frame *f)
{
	return performer_eval_script(ms, PERFORMER_PERFORM, 1.8, t, peak, f);
}

int performer_eval_script(const struct markerset *ms, int script, double cadence_hz, double t, double peak,
			  struct performer_frame *f)
{
	static const char *singles[4] = { "lhand", "rhand", "lfoot", "rfoot" };
	static const char *segs[3] = { "head", "chest", "pelvis" };
	/* Cluster origins in their segment frames (the marker set's nominal
	 * placements). */
	static const double cl_off[3][3] = { { 0, 0.20, -0.01 }, { 0, 0.18, -0.12 }, { 0, 0.05, -0.12 } };
	double Rp[9], Rc[9], Rh[9], pelvis[3], chest[3], head[3];
	double yaw, r = ms->marker_diameter / 2;
	int idx[4], cl[3];
	struct pose q;

	for (int i = 0; i < 4; i++)
		if ((idx[i] = find_label(ms, singles[i])) < 0 || ms->markers[idx[i]].cluster >= 0)
			return -EINVAL;
	for (int i = 0; i < 3; i++)
		if ((cl[i] = find_cluster(ms, segs[i])) < 0)
			return -EINVAL;
	switch (script) {
	case PERFORMER_PERFORM: pose_perform(t, &q); break;
	case PERFORMER_IDLE: pose_idle(t, &q); break;
	case PERFORMER_PUNCHES: pose_punches(t, &q); break;
	case PERFORMER_WALK:
		if (!(cadence_hz > 0 && cadence_hz <= 5))
			return -EINVAL;
		pose_walk(t, cadence_hz, &q);
		break;
	case PERFORMER_TURN: pose_turn(t, &q); break;
	case PERFORMER_DODGE: pose_dodge(t, &q); break;
	case PERFORMER_STEP: pose_step(t, &q); break;
	case PERFORMER_DEMO: pose_demo(t, &q); break;
	default: return -EINVAL;
	}
	memset(f, 0, sizeof(*f));
	f->nmarkers = ms->nmarkers;

	yaw = q.yaw;
	memcpy(pelvis, q.pelvis, sizeof(pelvis));
	rot_yaw_pitch(yaw, q.pitch_p, Rp);
	apply(Rp, pelvis, (double[3]){ 0, 0.25, 0 }, chest);
	rot_yaw_pitch(q.yaw_c, q.pitch_c, Rc);
	apply(Rc, chest, (double[3]){ 0, 0.30, 0 }, head);
	rot_yaw_pitch(q.yaw_h, q.pitch_h, Rh);

	const double *R_of[3] = { Rh, Rc, Rp }, *O_of[3] = { head, chest, pelvis };
	for (int s = 0; s < 3; s++) {
		const struct markerset_cluster *k = &ms->clusters[cl[s]];
		double origin[3];
		apply(R_of[s], O_of[s], cl_off[s], origin);
		for (int j = 0; j < k->nmarkers; j++)
			apply(R_of[s], origin, ms->markers[k->marker[j]].p, f->markers[k->marker[j]].p);
	}

	/* Hands and feet in the pelvis-yaw frame. */
	rot_yaw_pitch(yaw, 0, Rp);
	double base[3] = { pelvis[0], 0, pelvis[2] };
	for (int s = 0; s < 2; s++) {
		apply(Rp, base, q.hand[s], f->markers[idx[s]].p);
		apply(Rp, base, q.foot[s], f->markers[idx[2 + s]].p);
	}
	for (int i = 0; i < f->nmarkers; i++) {
		f->markers[i].radius = r;
		f->markers[i].peak = peak;
		f->markers[i].id = i;
	}

	/* Occluders: torso, head, upper arms + forearms, legs. */
	struct sim_occluder *o = f->occluders;
	double top[3], sh[3], elbow[3];
	memcpy(o[0].a, pelvis, sizeof(pelvis));
	apply(Rc, chest, (double[3]){ 0, 0.22, 0 }, top);
	memcpy(o[0].b, top, sizeof(top));
	o[0].radius = 0.10;
	apply(Rc, head, (double[3]){ 0, 0.10, 0 }, o[1].a);
	memcpy(o[1].b, o[1].a, sizeof(o[1].a));
	o[1].radius = 0.085;
	for (int s = 0; s < 2; s++) {
		const double *hand = f->markers[idx[s]].p;
		apply(Rc, chest, (double[3]){ s ? -0.18 : 0.18, 0.20, 0 }, sh);
		for (int i = 0; i < 3; i++)
			elbow[i] = 0.5 * (sh[i] + hand[i]);
		elbow[1] -= 0.12;
		/* Upper arm only: the forearm lies under the hand marker (on the
		 * back of the hand), so it rarely hides it from cameras above. */
		memcpy(o[2 + s].a, sh, sizeof(sh));
		memcpy(o[2 + s].b, elbow, sizeof(elbow));
		o[2 + s].radius = 0.04;
		const double *foot = f->markers[idx[2 + s]].p;
		apply(Rp, base, (double[3]){ s ? -0.10 : 0.10, 0.90, 0 }, o[4 + s].a);
		for (int i = 0; i < 3; i++)
			o[4 + s].b[i] = foot[i];
		o[4 + s].b[1] += 0.12;
		o[4 + s].b[2] -= 0.06;
		o[4 + s].radius = 0.055;
	}
	f->noccluders = 6;
	memcpy(f->pelvis, pelvis, sizeof(pelvis));
	f->yaw = yaw;
	f->crossing = q.crossing;
	return 0;
}

int performer_booth_rig(struct camera cams[3])
{
	static const double eye[3][3] = { { -2.45, 2.30, -0.85 }, { 2.30, 2.20, -1.05 }, { 0.30, 2.50, -2.80 } };
	static const double dist[3][5] = { { -0.21, 0.06, 0.0004, -0.0003, 0 },
					   { -0.19, 0.05, -0.0002, 0.0005, 0 },
					   { -0.22, 0.07, 0.0003, 0.0001, 0 } };
	const double target[3] = { 0, 0.9, 0.05 };

	for (int i = 0; i < 3; i++) {
		camera_look_at(&cams[i], 640, 480, 46.0 * PI / 180.0, eye[i], target);
		cams[i].id = i;
		cams[i].serial[0] = 'S';
		cams[i].serial[1] = (char)('0' + i);
		cams[i].serial[2] = '\0';
		memcpy(cams[i].dist, dist[i], sizeof(dist[i]));
		cams[i].K[2] += 2.5 - 2.0 * i;
		cams[i].K[5] -= 1.5 + i;
	}
	return 3;
}

int performer_camera_blocked(double t, int cam)
{
	return cam == 0 && t >= 43.0 && t < 44.0;
}

int performer_event_visible(const struct markerset *ms, double t, int cam, int m)
{
	if (performer_camera_blocked(t, cam))
		return 0;
	if (t >= 22.0 && t < 22.5 && (cam == 0 || cam == 1) && !strcmp(ms->markers[m].label, "lhand"))
		return 0;
	return 1;
}
