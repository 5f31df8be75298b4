/* frame_folder.h - the frame-folder layout of DESIGN.md (DIR/cam<id>/NNNNNN.pgm
 * or .png; files with the same number are one synchronised group), checked
 * as a whole before any frame is read, so that a folder problem is an error
 * that names it instead of a quiet early stop:
 *  - DIR missing or not a folder;
 *  - a calibrated camera without its cam<id> folder;
 *  - two folders naming the same camera (cam0 and cam00);
 *  - a frame present as both .pgm and .png;
 *  - a frame number that no camera has, below the last one (a gap).
 * A frame that only some cameras have is allowed (that camera had no frame
 * for the group) and counted. Folders of uncalibrated cameras are listed
 * so the tool can warn about them. */
#ifndef DOPPEL_TOOLS_FRAME_FOLDER_H
#define DOPPEL_TOOLS_FRAME_FOLDER_H

#include <stddef.h>

#define FRAME_FOLDER_MAX_CAMERAS 8
#define FRAME_FOLDER_MAX_FRAMES 1000000

struct frame_folder {
	char dir[4096];
	int ncams;                                     /* = the calibrated cameras */
	int ids[FRAME_FOLDER_MAX_CAMERAS];
	char cam_dir[FRAME_FOLDER_MAX_CAMERAS][256];   /* "cam0" as found on disk */
	long nframes;                                  /* last frame number + 1 */
	long missing[FRAME_FOLDER_MAX_CAMERAS];        /* frames below nframes a camera lacks */
	int nextra;                                    /* cam<id> folders not calibrated */
	int extra_ids[FRAME_FOLDER_MAX_CAMERAS];
};

/* Scans dir for the cameras ids[0..ncams-1]. 0, or -errno / -EINVAL with a
 * one-line message naming the folder or file in err. */
int frame_folder_scan(const char *dir, const int *ids, int ncams, struct frame_folder *out, char *err,
		      size_t errlen);

/* Path of frame n of camera index c (order of ids) into buf, or NULL when
 * that camera has no such frame. */
const char *frame_folder_path(const struct frame_folder *ff, int c, long n, char *buf, size_t len);

#endif
