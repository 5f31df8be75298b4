/* test_capd_assembler.c - the frame-group assembler: complete, partial and
 * late groups, order, frames before their edge, bad frames. */
#include <stdint.h>
#include <stdlib.h>

#include "app/assembler.h"
#include "capd_check.h"
#include "doppel/wire.h"

#define W 8
#define H 4
#define MS 1000000ull

static uint8_t px[W * H];

static struct cam_frame frame(int cam, uint32_t id, uint64_t t_avail)
{
	struct cam_frame f = { 0 };
	f.cam = cam;
	f.sync_id = id;
	f.t_exposure_ns = t_avail;
	f.t_available_ns = t_avail;
	f.payload = CAM_PAYLOAD_IMAGE;
	f.width = W;
	f.height = H;
	f.pixels = px;
	f.stride = W;
	return f;
}

static struct assembler *make(void)
{
	struct assembler_params p = { .ncams = 3, .deadline_ns = 6 * MS };
	struct assembler *a;
	for (int c = 0; c < 3; c++) {
		p.width[c] = W;
		p.height[c] = H;
	}
	if (assembler_create(&a, &p))
		abort();
	return a;
}

int main(void)
{
	struct assembler *a;
	const struct assembler_group *g;
	struct cam_frame f;

	for (int i = 0; i < W * H; i++)
		px[i] = (uint8_t)i;

	/* Legend: all three cameras in time -> one complete group at once. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 0, 100 * MS });
	for (int c = 0; c < 3; c++) {
		f = frame(c, 0, 101 * MS);
		CHECK_EQ(assembler_frame(a, &f, 101 * MS), 0, "in-time frame joins");
	}
	g = assembler_peek(a);
	CHECK(g && !g->partial && g->sync_id == 0, "complete group published without waiting");
	CHECK(g && g->cams[2].pixels && g->cams[2].pixels[5] == 5, "pixels copied");
	assembler_release(a);
	CHECK(!assembler_peek(a), "nothing more");
	assembler_destroy(a);

	/* Legend: camera 1 never comes -> nothing before the deadline, a
	 * partial group flagged DROPPED at it; its late frame counts late. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 7, 100 * MS });
	f = frame(0, 7, 101 * MS);
	assembler_frame(a, &f, 101 * MS);
	f = frame(2, 7, 102 * MS);
	assembler_frame(a, &f, 102 * MS);
	assembler_expire(a, 105 * MS);
	CHECK(!assembler_peek(a), "no group before the deadline");
	CHECK_EQ(assembler_next_deadline(a), 106 * MS, "deadline = edge + 6 ms");
	assembler_expire(a, 106 * MS);
	g = assembler_peek(a);
	CHECK(g && g->partial && g->cams[1].status == DOPPEL_CAM_DROPPED &&
		      g->cams[0].status == DOPPEL_CAM_CONTRIBUTED, "partial group at the deadline, cam1 dropped");
	assembler_release(a);
	f = frame(1, 7, 107 * MS);
	CHECK_EQ(assembler_frame(a, &f, 107 * MS), 1, "frame after publication is late");
	CHECK_EQ(assembler_stats(a)->cam[1].late, 1, "late counted");
	CHECK_EQ(assembler_stats(a)->cam[1].dropped, 1, "dropped counted");
	assembler_destroy(a);

	/* Legend: a frame whose t_available is past the deadline (delivered
	 * while the group is still open) is flagged LATE, not used. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 1, 100 * MS });
	f = frame(0, 1, 101 * MS);
	assembler_frame(a, &f, 101 * MS);
	f = frame(1, 1, 101 * MS);
	assembler_frame(a, &f, 101 * MS);
	f = frame(2, 1, 107 * MS);
	CHECK_EQ(assembler_frame(a, &f, 105 * MS), 1, "available after the deadline -> late");
	g = assembler_peek(a);
	CHECK(g && g->partial && g->cams[2].status == DOPPEL_CAM_LATE && !g->cams[2].pixels,
	      "late camera flagged and not used");
	assembler_release(a);
	assembler_destroy(a);

	/* Legend: a newer group complete before an older one -> held back;
	 * the older is published first (at its deadline), then the newer. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 10, 100 * MS });
	assembler_sync(a, &(struct sync_event){ 11, 110 * MS });
	for (int c = 0; c < 3; c++) {
		f = frame(c, 11, 111 * MS);
		assembler_frame(a, &f, 111 * MS);
	}
	CHECK(!assembler_peek(a), "newer complete group waits for the older (which is open)");
	assembler_expire(a, 111 * MS); /* 10's deadline (106) has passed */
	g = assembler_peek(a);
	CHECK(g && g->sync_id == 10 && g->partial, "older published first, partial");
	assembler_release(a);
	g = assembler_peek(a);
	CHECK(g && g->sync_id == 11 && !g->partial, "then the newer, complete");
	assembler_release(a);
	assembler_destroy(a);

	/* Legend: frames before their sync edge open the group (reference =
	 * arrival); the edge itself is then ignored as already seen. */
	a = make();
	f = frame(0, 3, 50 * MS);
	CHECK_EQ(assembler_frame(a, &f, 50 * MS), 0, "frame before its edge opens the group");
	CHECK_EQ(assembler_sync(a, &(struct sync_event){ 3, 49 * MS }), -EALREADY, "its edge is not a new group");
	CHECK_EQ(assembler_sync(a, &(struct sync_event){ 2, 40 * MS }), -EALREADY, "an older edge is ignored");
	assembler_destroy(a);

	/* Legend: frames that do not fit are rejected and counted. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 0, 0 });
	struct { const char *legend; int cam, w, h, payload; size_t nstripes; } bad[] = {
		{ "camera index past the rig", 3, W, H, CAM_PAYLOAD_IMAGE, 0 },
		{ "negative camera", -1, W, H, CAM_PAYLOAD_IMAGE, 0 },
		{ "wrong width", 0, W + 1, H, CAM_PAYLOAD_IMAGE, 0 },
		{ "wrong height", 0, W, H - 1, CAM_PAYLOAD_IMAGE, 0 },
		{ "unknown payload", 0, W, H, 7, 0 },
		{ "too many stripes", 0, W, H, CAM_PAYLOAD_STRIPES, ASSEMBLER_MAX_STRIPES + 1 },
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		static struct blob_stripe st[1];
		f = frame(bad[i].cam, 0, 1);
		f.width = bad[i].w;
		f.height = bad[i].h;
		f.payload = (enum cam_payload)bad[i].payload;
		f.stripes = st;
		f.nstripes = bad[i].nstripes;
		CHECK(assembler_frame(a, &f, 1) == -EINVAL, "%s: not rejected", bad[i].legend);
	}
	f = frame(0, 0, 1);
	f.flags = CAM_FRAME_CORRUPT;
	CHECK(assembler_frame(a, &f, 1) == -EINVAL, "corrupt frame rejected");
	assembler_destroy(a);

	/* Legend: sync ids wrap around 2^32 without reordering. */
	a = make();
	assembler_sync(a, &(struct sync_event){ 0xFFFFFFFFu, 100 * MS });
	CHECK_EQ(assembler_sync(a, &(struct sync_event){ 0, 110 * MS }), 0, "id 0 after 0xFFFFFFFF is newer");
	assembler_expire(a, 200 * MS);
	g = assembler_peek(a);
	CHECK(g && g->sync_id == 0xFFFFFFFFu, "wrapped ids keep their order");
	assembler_release(a);
	assembler_destroy(a);
	CHECK_DONE();
}
