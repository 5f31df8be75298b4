/* libFuzzer: bulk-in transfers from a camera (untrusted) into the flex3
 * decoder and, for every frame it accepts, blob merging. The first input
 * byte picks the model (4- or 8-byte stripes); the rest is split into
 * transfers at 0xff 0xfe markers, so frames can span transfers. */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "hal/flex3_proto.h"
#include "vision/blob.h"

static struct blob_extractor *ex;

static void on_frame(void *user, const struct blob_stripe *s, size_t n, uint32_t frame_no)
{
	struct blob out[32];
	(void)user;
	(void)frame_no;
	/* The decoder promises sorted, in-image, non-overlapping stripes:
	 * blob_extract_stripes must accept every frame it emits. */
	if (blob_extract_stripes(ex, s, n, out, 32) == -EINVAL)
		__builtin_trap();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static struct blob_stripe buf[512];
	struct flex3_callbacks cb = {on_frame, NULL, NULL, NULL};
	struct flex3_decoder d;
	const struct flex3_model *m;
	size_t start;

	if (!ex) {
		struct blob_params p;
		blob_params_default(&p);
		p.max_runs = 512;
		p.min_roundness = 0;
		if (blob_extractor_create(&ex, &p, 710, 480))
			return 0;
	}
	if (size < 1)
		return 0;
	m = (data[0] & 1) ? flex3_model_find(0x0156) : flex3_model_fallback();
	flex3_decoder_init(&d, m, buf, sizeof(buf) / sizeof(buf[0]), &cb);
	data++;
	size--;
	start = 0;
	for (size_t i = 0; i <= size; i++) {
		int boundary = i == size || (i + 1 < size && data[i] == 0xff && data[i + 1] == 0xfe);
		if (!boundary)
			continue;
		flex3_decoder_feed(&d, data + start, i - start);
		if (i == size)
			break;
		start = i + 2;
		i++;
	}
	return 0;
}
