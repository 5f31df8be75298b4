/* daemon.h - doppel-capd as a library: option parsing, setup of the
 * backends, sockets and the core, and the main loop (live or replay).
 * apps/doppel_capd.c is main() around daemon_run(); the latency benchmark
 * runs it in-process. */
#ifndef DOPPEL_APP_DAEMON_H
#define DOPPEL_APP_DAEMON_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What a run measured: marker frames sent, and over them the latency from
 * the group's frames being available (the latest camera's t_available; the
 * deadline for a partial group) to the datagram handed to the kernel, and
 * from the sync edge (which adds the exposure) to the same. */
struct daemon_report {
	uint64_t frames, partial;
	double ready_p50_us, ready_p99_us, ready_max_us;
	double sync_p50_us, sync_p99_us, sync_max_us;
	/* The same frames by stage (enum daemon_stage), percentiles in us. */
	double stage_p50_us[4], stage_p99_us[4];
};

enum daemon_stage {
	DAEMON_STAGE_EXPOSURE, /* mid-exposure -> the group's frames available */
	DAEMON_STAGE_WAIT,     /* frames available (a partial group: its deadline) -> processing starts */
	DAEMON_STAGE_VISION,   /* blobs, reconstruction, labelling (t_processed_ns on the wire) */
	DAEMON_STAGE_SEND,     /* processed -> sendto returned (encode, send) */
};

/* Runs the daemon with command-line arguments (argv[0] is the program).
 * Returns the process exit code: 0 after a clean shutdown, 1 on a runtime
 * error, 2 on bad options or configuration. report may be NULL. */
int daemon_run(int argc, char **argv, struct daemon_report *report);

#ifdef __cplusplus
}
#endif
#endif
