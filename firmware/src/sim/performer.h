/* performer.h - a scripted kinematic performer wearing the booth13 marker
 * set, the synthetic booth rig it performs in, and the scripted events of
 * the labelling test (hand hidden from two cameras, camera blocked).
 *
 * The body is a pelvis that sways and turns, a chest and a head on top, two
 * hands that wave and cross in front of the chest, and two feet stepping in
 * place. Clusters follow the marker-set geometry exactly; body parts are
 * capsule occluders, so markers on the back are hidden from cameras in
 * front and hands in front of the torso from cameras behind.
 */
#ifndef DOPPEL_SIM_PERFORMER_H
#define DOPPEL_SIM_PERFORMER_H

#include "sim/sim.h"
#include "vision/markerset.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PERFORMER_MAX_OCCLUDERS 8

struct performer_frame {
	int nmarkers;                         /* = markerset nmarkers */
	struct sim_marker markers[MARKERSET_MAX_MARKERS]; /* id = marker index */
	int noccluders;
	struct sim_occluder occluders[PERFORMER_MAX_OCCLUDERS];
	double pelvis[3];                     /* pelvis joint, world */
	double yaw;                           /* heading, radians about +Y (0 = facing +Z) */
	double crossing;                      /* 0 = hands apart, 1 = fully crossed */
};

/* Evaluates the performer at time t (seconds) for marker set ms (booth13
 * labels: clusters head/chest/pelvis, singles lhand/rhand/lfoot/rfoot).
 * peak is the marker brightness in DN. 0, or -EINVAL if ms lacks one of the
 * booth13 clusters or singles. */
int performer_eval(const struct markerset *ms, double t, double peak, struct performer_frame *f);

/* Named scripts. PERFORMER_PERFORM is the 60 s performance above (the one
 * the labelling test and the scripted events belong to). */
enum performer_script {
	PERFORMER_PERFORM = 0, /* sway, turns, hands waving and crossing, stepping */
	PERFORMER_IDLE,        /* standing still, breathing, arms at the sides */
	PERFORMER_PUNCHES,     /* guard up, alternating punches every 0.8 s */
	PERFORMER_WALK,        /* walking in place at a set cadence */
	PERFORMER_TURN,        /* turning on the spot to +-80 degrees, 8 s period */
	PERFORMER_DODGE,       /* a sideways duck every 3 s, alternating sides */
	PERFORMER_STEP,        /* stepping around a 0.6 x 0.5 m loop in 10 s */
	PERFORMER_DEMO,        /* scripts/demo's 13 s: stand 3 s, walk in place 5 s, punch 3.5 s, stand 1.5 s */
	PERFORMER_SCRIPT_COUNT
};

/* The script called name ("walk"), or -1. */
int performer_script_find(const char *name);
/* The name of a script, or NULL. */
const char *performer_script_name(int script);
/* "perform, idle, ..." for messages. */
const char *performer_script_names(void);

/* performer_eval for any script; cadence_hz (steps per second, 0..5] is
 * used by PERFORMER_WALK. 0 or -EINVAL (bad script, cadence or ms). */
int performer_eval_script(const struct markerset *ms, int script, double cadence_hz, double t, double peak,
			  struct performer_frame *f);

/* The synthetic booth: three 640x480 cameras with ~46 degree HFOV, 2.5 to
 * 3.3 m from the centre of the capture area, behind and beside the player,
 * with mild barrel distortion. Fills cams[0..2]; returns 3. */
int performer_booth_rig(struct camera cams[3]);

/* Scripted visibility events of the 60 s performance: 0 if marker index m
 * must be hidden from camera cam at time t, else 1. Events: lhand hidden
 * from cameras 0 and 1 for 0.5 s from 22.0 s (hands crossed); camera 0
 * blocked for 1 s from 43.0 s. */
int performer_event_visible(const struct markerset *ms, double t, int cam, int m);

/* 1 if camera cam is blocked (sees nothing) at time t. */
int performer_camera_blocked(double t, int cam);

#ifdef __cplusplus
}
#endif
#endif
