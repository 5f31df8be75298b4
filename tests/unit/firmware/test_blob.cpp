// Blob extraction: accuracy bars of issue 3 on area-sampled synthetic frames,
// an exact comparison with a flood-fill reference, stripes, masks, filters.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include "sim/sim.h"
#include "vision/blob.h"
#include "vision/blobfit.h"
}

namespace {

constexpr int W = 640, H = 480;

struct Frame {
	std::vector<uint8_t> px = std::vector<uint8_t>(W * H);
};

// Discs on a jittered grid, spaced so that they never touch.
std::vector<sim_disc> grid_discs(sim_rng &rng, double rmin, double rmax, double pmin, double pmax,
				 int spacing)
{
	std::vector<sim_disc> d;
	for (int gy = spacing; gy < H - spacing; gy += spacing)
		for (int gx = spacing; gx < W - spacing; gx += spacing) {
			sim_disc s;
			s.x = gx + sim_rng_uniform(&rng) - 0.5;
			s.y = gy + sim_rng_uniform(&rng) - 0.5;
			s.radius = rmin + (rmax - rmin) * sim_rng_uniform(&rng);
			s.peak = pmin + (pmax - pmin) * sim_rng_uniform(&rng);
			s.id = (int)d.size();
			d.push_back(s);
		}
	return d;
}

struct Score {
	int found = 0, truth = 0, extra = 0;
	double se = 0; // summed squared centroid error, px^2
	double rms() const { return found ? std::sqrt(se / found) : 1e9; }
	double recall() const { return truth ? (double)found / truth : 0; }
};

// Matches each truth disc to the nearest blob within 1 px.
void score(const std::vector<sim_disc> &truth, const blob *b, int n, Score &s)
{
	std::vector<int> used(n, 0);
	for (const auto &t : truth) {
		int best = -1;
		double bd = 1.0;
		for (int i = 0; i < n; i++) {
			double d = std::hypot(b[i].x - t.x, b[i].y - t.y);
			if (d < bd) {
				bd = d;
				best = i;
			}
		}
		s.truth++;
		if (best >= 0 && !used[best]) {
			used[best] = 1;
			s.found++;
			s.se += bd * bd;
		}
	}
	for (int i = 0; i < n; i++)
		s.extra += !used[i];
}

struct Case {
	const char *legend;
	double rmin, rmax, pmin, pmax, noise, blur;
	double max_rms, min_recall;
	int refine = -1; // blob_params.refine_grow; -1 keeps the default (1); 0 also
	                 // turns the model fit off (the plain threshold centroid)
};

void PrintTo(const Case &c, std::ostream *os) { *os << c.legend; }

class BlobAccuracy : public ::testing::TestWithParam<Case> {};

TEST_P(BlobAccuracy, MeetsBars)
{
	const Case &c = GetParam();
	sim_render_params rp;
	sim_render_params_default(&rp);
	rp.background = 4;
	rp.noise_sigma = c.noise;
	rp.blur_sigma = c.blur;
	rp.samples = 16;
	sim_renderer *r = nullptr;
	ASSERT_EQ(sim_renderer_create(&r, W, H, &rp, 1234), 0);
	blob_params bp;
	blob_params_default(&bp);
	bp.max_blobs = 1024;
	if (c.refine >= 0)
		bp.refine_grow = c.refine;
	if (c.refine == 0)
		bp.fit = 0;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	sim_rng rng;
	sim_rng_seed(&rng, 42);
	Frame f;
	std::vector<blob> out(512);
	Score s;
	for (int frame = 0; frame < 8; frame++) {
		auto d = grid_discs(rng, c.rmin, c.rmax, c.pmin, c.pmax, 24);
		ASSERT_EQ(sim_render(r, d.data(), d.size(), f.px.data(), W), 0);
		int n = blob_extract(ex, f.px.data(), W, nullptr, out.data(), out.size());
		ASSERT_GE(n, 0);
		score(d, out.data(), n, s);
	}
	std::printf("%s: %d/%d found, rms %.4f px, %d extra\n", c.legend, s.found, s.truth,
		    s.rms(), s.extra);
	EXPECT_LE(s.rms(), c.max_rms) << c.legend;
	EXPECT_GE(s.recall(), c.min_recall) << c.legend;
	EXPECT_EQ(s.extra, 0) << c.legend;
	blob_extractor_destroy(ex);
	sim_renderer_destroy(r);
}

INSTANTIATE_TEST_SUITE_P(
	Bars, BlobAccuracy,
	::testing::Values(
		// legend, radius, peak, noise, blur, max rms, min recall
		Case{ "clean hard discs r 2-5 peak 150-250", 2, 5, 150, 250, 0, 0, 0.02, 1.0 },
		Case{ "clean blurred discs r 2-5 peak 150-250", 2, 5, 150, 250, 0, 0.5, 0.02, 1.0 },
		Case{ "noise 4 DN r 2-5 peak 150-250", 2, 5, 150, 250, 4, 0.5, 0.06, 1.0 },
		Case{ "corner: noise 4 DN hard r 2 peak 150", 2, 2, 150, 150, 4, 0, 0.06, 1.0 },
		Case{ "corner: clean blurred r 2 peak 150", 2, 2, 150, 150, 0, 0.5, 0.02, 1.0 },
		// Without the window refinement (refine_grow 0: the plain
		// (pixel - threshold) centroid) the smallest, dimmest markers with
		// (nearly) hard edges miss the 0.02 px bar: the kink of the weight
		// at the disc edge biases the centroid with the sub-pixel phase
		// (0.024 px hard, 0.034 px at blur 0.3 px). That is why the
		// refinement is on by default; these cases pin the reason down.
		Case{ "threshold centroid: clean hard r 2 peak 150", 2, 2, 150, 150, 0, 0, 0.03, 1.0, 0 },
		Case{ "threshold centroid: clean blur 0.3 r 2 peak 150", 2, 2, 150, 150, 0, 0.3, 0.04, 1.0, 0 },
		Case{ "threshold centroid: clean hard r 2-5 peak 150-250", 2, 5, 150, 250, 0, 0, 0.02, 1.0, 0 },
		Case{ "threshold centroid: noise 4 DN r 2-5 peak 150-250", 2, 5, 150, 250, 4, 0.5, 0.06, 1.0, 0 },
		Case{ "clean hard r 2 peak 150", 2, 2, 150, 150, 0, 0, 0.02, 1.0 },
		Case{ "clean blur 0.3 r 2 peak 150", 2, 2, 150, 150, 0, 0.3, 0.02, 1.0 },
		Case{ "recall noise 4 DN r 1.5-4 peak 100-250", 1.5, 4, 100, 250, 4, 0.5, 0.1,
		      0.995 }),
	[](const ::testing::TestParamInfo<Case> &i) { return std::to_string(i.index); });


// Reference: flood fill with 8-connectivity, same weights.
struct RefBlob {
	int64_t w, wx, wy, n;
};

std::vector<RefBlob> reference(const std::vector<uint8_t> &img, int w, int h, int thr)
{
	std::vector<int> seen(w * h, 0);
	std::vector<RefBlob> out;
	std::vector<int> stack;
	for (int i = 0; i < w * h; i++) {
		if (seen[i] || img[i] <= thr)
			continue;
		RefBlob b{ 0, 0, 0, 0 };
		stack.push_back(i);
		seen[i] = 1;
		while (!stack.empty()) {
			int p = stack.back();
			stack.pop_back();
			int x = p % w, y = p / w, v = img[p] - thr;
			b.w += v;
			b.wx += (int64_t)v * x;
			b.wy += (int64_t)v * y;
			b.n++;
			for (int dy = -1; dy <= 1; dy++)
				for (int dx = -1; dx <= 1; dx++) {
					int nx = x + dx, ny = y + dy;
					if (nx < 0 || ny < 0 || nx >= w || ny >= h)
						continue;
					int q = ny * w + nx;
					if (!seen[q] && img[q] > thr) {
						seen[q] = 1;
						stack.push_back(q);
					}
				}
		}
		out.push_back(b);
	}
	return out;
}

TEST(Blob, MatchesFloodFillReferenceOnRandomImagesOfOddSizes)
{
	const int sizes[][2] = { { 37, 23 }, { 640, 480 }, { 16, 1 }, { 1, 16 }, { 129, 65 } };
	sim_rng rng;
	sim_rng_seed(&rng, 7);
	for (auto &sz : sizes) {
		int w = sz[0], h = sz[1];
		for (int density = 1; density <= 9; density += 4) {
			std::vector<uint8_t> img(w * h);
			for (auto &p : img)
				p = sim_rng_uniform(&rng) * 10 < density ? (uint8_t)(sim_rng_next(&rng) & 0xFF)
									  : 0;
			blob_params bp;
			blob_params_default(&bp);
			bp.refine_grow = 0; // compare the raw (pixel - threshold) centroids
			bp.fit = 0;
			bp.min_snr = 0;
			bp.threshold = 100;
			bp.min_roundness = 0;
			bp.max_area = 1u << 30;
			bp.max_blobs = 1u << 20;
			bp.max_runs = (uint32_t)(w * h);
			blob_extractor *ex = nullptr;
			ASSERT_EQ(blob_extractor_create(&ex, &bp, w, h), 0);
			std::vector<blob> out(w * h);
			int n = blob_extract(ex, img.data(), w, nullptr, out.data(), out.size());
			auto ref = reference(img, w, h, 100);
			ASSERT_EQ(n, (int)ref.size()) << w << "x" << h << " density " << density;
			// Both are in order of each component's first pixel in scan order.
			for (int i = 0; i < n; i++) {
				ASSERT_EQ(out[i].area, ref[i].n);
				ASSERT_DOUBLE_EQ(out[i].weight, (double)ref[i].w);
				ASSERT_DOUBLE_EQ(out[i].x, (double)ref[i].wx / ref[i].w);
				ASSERT_DOUBLE_EQ(out[i].y, (double)ref[i].wy / ref[i].w);
			}
			blob_extractor_destroy(ex);
		}
	}
}

TEST(Blob, StripesGiveTheSameBlobsAsPixels)
{
	sim_render_params rp;
	sim_render_params_default(&rp);
	rp.noise_sigma = 4;
	sim_renderer *r = nullptr;
	ASSERT_EQ(sim_renderer_create(&r, W, H, &rp, 99), 0);
	sim_rng rng;
	sim_rng_seed(&rng, 5);
	auto d = grid_discs(rng, 1, 6, 60, 250, 20);
	// Add touching pairs so the merge paths run too.
	for (int i = 0; i < 10; i++)
		d.push_back(sim_disc{ d[i].x + 4, d[i].y + 3, 3, 200, -1 });
	Frame f;
	ASSERT_EQ(sim_render(r, d.data(), d.size(), f.px.data(), W), 0);
	blob_params bp;
	blob_params_default(&bp);
	bp.refine_grow = 0; // compare the raw (pixel - threshold) centroids
	bp.fit = 0;
	bp.min_snr = 0;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	bp.max_blobs = 1024;
	blob_extractor_destroy(ex);
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	std::vector<blob> a(1024), b(1024);
	std::vector<blob_stripe> st(20000);
	int na = blob_extract(ex, f.px.data(), W, nullptr, a.data(), a.size());
	int ns = sim_stripes(f.px.data(), W, H, W, bp.threshold, st.data(), st.size());
	ASSERT_GT(ns, 0);
	int nb = blob_extract_stripes(ex, st.data(), ns, b.data(), b.size());
	ASSERT_GT(na, 400);
	ASSERT_EQ(na, nb);
	for (int i = 0; i < na; i++) {
		EXPECT_EQ(a[i].x, b[i].x);
		EXPECT_EQ(a[i].y, b[i].y);
		EXPECT_EQ(a[i].area, b[i].area);
		EXPECT_EQ(a[i].flags, b[i].flags);
		EXPECT_EQ(a[i].peak, b[i].peak);
	}
	blob_extractor_destroy(ex);
	sim_renderer_destroy(r);
}

TEST(Blob, RejectsBadStripes)
{
	blob_params bp;
	blob_params_default(&bp);
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, 64, 64), 0);
	blob out[4];
	struct {
		const char *legend;
		blob_stripe s[2];
		size_t n;
	} cases[] = {
		{ "line outside the frame", { { 64, 0, 3, 0, 0, 0 } }, 1 },
		{ "empty stripe", { { 1, 5, 5, 0, 0, 0 } }, 1 },
		{ "x end outside the frame", { { 1, 60, 65, 0, 0, 0 } }, 1 },
		{ "lines out of order", { { 5, 0, 3, 0, 0, 0 }, { 4, 0, 3, 0, 0, 0 } }, 2 },
		{ "overlapping on a line", { { 5, 0, 3, 0, 0, 0 }, { 5, 2, 6, 0, 0, 0 } }, 2 },
	};
	for (auto &c : cases)
		EXPECT_EQ(blob_extract_stripes(ex, c.s, c.n, out, 4), -EINVAL) << c.legend;
	blob_stripe ok[2] = { { 5, 0, 3, 0, 0, 0 }, { 6, 3, 4, 0, 0, 0 } };
	ASSERT_EQ(blob_extract_stripes(ex, ok, 2, out, 4), 1);
	EXPECT_EQ(out[0].area, 4u);
	EXPECT_TRUE(out[0].flags & BLOB_EDGE);
	blob_extractor_destroy(ex);
}

TEST(Blob, FloodedFrameReportsNoBuffers)
{
	blob_params bp;
	blob_params_default(&bp);
	bp.max_runs = 100;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, 64, 64), 0);
	std::vector<uint8_t> img(64 * 64);
	for (int i = 0; i < 64 * 64; i++)
		img[i] = ((i % 64) % 2 == 0 && (i / 64) % 2 == 0) ? 255 : 0;
	blob out[8];
	EXPECT_EQ(blob_extract(ex, img.data(), 64, nullptr, out, 8), -ENOBUFS);
	blob_extractor_destroy(ex);
}

TEST(Blob, FiltersAndCap)
{
	sim_render_params rp;
	sim_render_params_default(&rp);
	rp.noise_sigma = 0;
	sim_renderer *r = nullptr;
	ASSERT_EQ(sim_renderer_create(&r, W, H, &rp, 1), 0);
	std::vector<sim_disc> d = {
		{ 100, 100, 0.6, 200, 0 },  // area ~4: below min_area
		{ 200, 100, 3.0, 200, 1 },  // kept
		{ 300, 100, 12.0, 200, 2 }, // area ~450: above max_area
		{ 400, 100, 3.0, 120, 3 },  // kept, lighter than 1
		{ 500, 100, 3.0, 250, 4 },  // kept, heaviest
	};
	// An elongated streak (a line of discs) is rejected by roundness.
	for (int i = 0; i < 12; i++)
		d.push_back(sim_disc{ 100.0 + i, 300, 1.2, 200, 5 });
	Frame f;
	ASSERT_EQ(sim_render(r, d.data(), d.size(), f.px.data(), W), 0);
	blob_params bp;
	blob_params_default(&bp);
	bp.min_area = 8;
	bp.max_area = 200;
	bp.min_roundness = 0.5f;
	bp.max_blobs = 2;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	blob out[8];
	int n = blob_extract(ex, f.px.data(), W, nullptr, out, 8);
	ASSERT_EQ(n, 2);
	// The two heaviest survive, in row order (left to right here).
	EXPECT_NEAR(out[0].x, 200, 0.05);
	EXPECT_NEAR(out[1].x, 500, 0.05);
	EXPECT_EQ(blob_extractor_stats(ex)->rejected, 3u);
	EXPECT_EQ(blob_extractor_stats(ex)->dropped, 1u);
	blob_extractor_destroy(ex);
	sim_renderer_destroy(r);
}

TEST(Blob, TouchingMarkersAreSplitOrFlaggedMerged)
{
	sim_render_params rp;
	sim_render_params_default(&rp);
	rp.noise_sigma = 0;
	sim_renderer *r = nullptr;
	ASSERT_EQ(sim_renderer_create(&r, W, H, &rp, 1), 0);
	struct {
		const char *legend;
		double dx, dy;
		int merged;
	} cases[] = {
		{ "single disc", 0, 0, 0 },
		{ "side by side", 5.5, 0, 1 },
		{ "one above the other", 0, 5.5, 1 },
		{ "diagonal", 4, 4, 1 },
	};
	for (int fit = 0; fit <= 1; fit++) {
		blob_params bp;
		blob_params_default(&bp);
		bp.fit = fit;
		blob_extractor *ex = nullptr;
		ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
		for (auto &c : cases) {
			std::vector<sim_disc> d = { { 300, 200, 3, 200, 0 } };
			if (c.dx != 0 || c.dy != 0)
				d.push_back(sim_disc{ 300 + c.dx, 200 + c.dy, 3, 200, 1 });
			Frame f;
			ASSERT_EQ(sim_render(r, d.data(), d.size(), f.px.data(), W), 0);
			blob out[4];
			int n = blob_extract(ex, f.px.data(), W, nullptr, out, 4);
			if (!fit || !c.merged) {
				// Without the fit a touching pair is one blob, flagged.
				ASSERT_EQ(n, 1) << c.legend;
				EXPECT_EQ(!!(out[0].flags & BLOB_MERGED), c.merged) << c.legend;
				continue;
			}
			// With the fit it is split into the two markers.
			ASSERT_EQ(n, 2) << c.legend;
			Score s;
			score(d, out, n, s);
			EXPECT_EQ(s.found, 2) << c.legend;
			EXPECT_LT(s.rms(), 0.02) << c.legend;
			for (int i = 0; i < n; i++)
				EXPECT_EQ(out[i].flags & (BLOB_SPLIT | BLOB_MERGED), BLOB_SPLIT) << c.legend;
		}
		blob_extractor_destroy(ex);
	}
	sim_renderer_destroy(r);
}

TEST(Blob, LearnedMaskHidesEveryStrayReflection)
{
	sim_render_params rp;
	sim_render_params_default(&rp);
	rp.noise_sigma = 4;
	sim_renderer *r = nullptr;
	ASSERT_EQ(sim_renderer_create(&r, W, H, &rp, 3), 0);
	sim_rng rng;
	sim_rng_seed(&rng, 11);
	// Static strays: small and large, dim and bright, fixed in the image.
	std::vector<sim_disc> strays;
	for (int i = 0; i < 40; i++)
		strays.push_back(sim_disc{ 10 + 620 * sim_rng_uniform(&rng), 10 + 460 * sim_rng_uniform(&rng),
					   0.7 + 3 * sim_rng_uniform(&rng), 40 + 215 * sim_rng_uniform(&rng),
					   -1 });
	blob_params bp;
	blob_params_default(&bp);
	blob_mask *mask = nullptr;
	ASSERT_EQ(blob_mask_create(&mask, W, H), 0);
	Frame f;
	for (int i = 0; i < 5; i++) {
		ASSERT_EQ(sim_render(r, strays.data(), strays.size(), f.px.data(), W), 0);
		ASSERT_EQ(blob_mask_learn(mask, f.px.data(), W, bp.threshold, 8), 0);
	}
	ASSERT_EQ(blob_mask_finish(mask, 2), 0);
	EXPECT_GT(blob_mask_hidden(mask), 100u);
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	std::vector<blob> out(512);
	int stray_blobs_masked = 0, stray_blobs_unmasked = 0, markers_found = 0, markers = 0;
	for (int frame = 0; frame < 20; frame++) {
		std::vector<sim_disc> d = strays;
		std::vector<sim_disc> mk;
		while (mk.size() < 13) {
			sim_disc m{ 20 + 600 * sim_rng_uniform(&rng), 20 + 440 * sim_rng_uniform(&rng), 2.5, 200,
				    (int)mk.size() };
			bool clear = true;
			for (auto &s : strays)
				clear &= std::hypot(s.x - m.x, s.y - m.y) > s.radius + 12;
			for (auto &o : mk)
				clear &= std::hypot(o.x - m.x, o.y - m.y) > 12;
			if (clear)
				mk.push_back(m);
		}
		d.insert(d.end(), mk.begin(), mk.end());
		ASSERT_EQ(sim_render(r, d.data(), d.size(), f.px.data(), W), 0);
		for (int pass = 0; pass < 2; pass++) {
			int n = blob_extract(ex, f.px.data(), W, pass ? mask : nullptr, out.data(), out.size());
			ASSERT_GE(n, 0);
			for (int i = 0; i < n; i++) {
				bool near_stray = false;
				for (auto &s : strays)
					near_stray |= std::hypot(s.x - out[i].x, s.y - out[i].y) < s.radius + 6;
				(pass ? stray_blobs_masked : stray_blobs_unmasked) += near_stray;
			}
			if (pass) {
				Score s;
				score(mk, out.data(), n, s);
				markers_found += s.found;
				markers += s.truth;
			}
		}
	}
	std::printf("stray blobs: %d without mask, %d with; markers %d/%d\n", stray_blobs_unmasked,
		    stray_blobs_masked, markers_found, markers);
	EXPECT_GT(stray_blobs_unmasked, 20 * 30);
	EXPECT_EQ(stray_blobs_masked, 0);
	EXPECT_EQ(markers_found, markers);
	blob_extractor_destroy(ex);
	blob_mask_destroy(mask);
	sim_renderer_destroy(r);
}

TEST(Blob, RejectsBadArguments)
{
	blob_params bp;
	blob_params_default(&bp);
	blob_extractor *ex = nullptr;
	EXPECT_EQ(blob_extractor_create(&ex, &bp, 0, 480), -EINVAL);
	EXPECT_EQ(blob_extractor_create(&ex, &bp, 70000, 480), -EINVAL);
	bp.min_area = 10;
	bp.max_area = 5;
	EXPECT_EQ(blob_extractor_create(&ex, &bp, 640, 480), -EINVAL);
	blob_params_default(&bp);
	ASSERT_EQ(blob_extractor_create(&ex, &bp, 64, 64), 0);
	blob_mask *m = nullptr;
	ASSERT_EQ(blob_mask_create(&m, 32, 32), 0);
	std::vector<uint8_t> img(64 * 64);
	blob out[1];
	EXPECT_EQ(blob_extract(ex, img.data(), 64, m, out, 1), -EINVAL);
	EXPECT_EQ(blob_extract(ex, img.data(), 32, nullptr, out, 1), -EINVAL);
	blob_mask_destroy(m);
	blob_extractor_destroy(ex);
}

// The solver itself: on images drawn from its own model (noise-free) every
// model recovers its parameters; bad arguments are refused. (Accuracy on
// images that are not the model's is test_blob_hard.cpp's job.)
TEST(BlobFit, RecoversItsOwnModelAndRefusesBadInput)
{
	static blobfit_pixels px;
	blobfit_pixels_init(&px);
	struct {
		blobfit_model m;
		blobfit_state truth, seed;
	} cases[] = {
		{ BLOBFIT_DISC, { 20.3, 19.6, 180, 2.4, 0.7, 5, 0, 0, 0, 0, 0, 0 },
		  { 20.5, 19.4, 150, 2.0, 0.6, 4, 0, 0, 0, 0, 0, 0 } },
		{ BLOBFIT_CUT, { 20.3, 19.6, 180, 3.0, 0.6, 5, 0.7, 0.8, 0, 0, 0, 0 },
		  { 20.1, 19.4, 160, 2.8, 0.6, 4, 0.6, 0.9, 0, 0, 0, 0 } },
		{ BLOBFIT_PAIR, { 18.8, 19.6, 180, 2.0, 0.6, 5, 0, 0, 21.4, 20.1, 150, 0.8 },
		  { 18.6, 19.5, 160, 1.8, 0.6, 4, 0, 0, 21.6, 20.2, 160, 0.5 } },
	};
	for (auto &c : cases) {
		px.n = 0;
		for (int y = 12; y < 28; y++)
			for (int x = 12; x < 28; x++) {
				px.x[px.n] = (float)x;
				px.y[px.n] = (float)y;
				px.v[px.n] = (float)blobfit_eval(&px, c.m, &c.truth, x, y);
				px.n++;
			}
		blobfit_result r;
		ASSERT_EQ(blobfit_run(&px, c.m, &c.seed, 30, &r), 0) << c.m;
		EXPECT_NEAR(r.s.x, c.truth.x, 2e-3) << c.m;
		EXPECT_NEAR(r.s.y, c.truth.y, 2e-3) << c.m;
		EXPECT_NEAR(r.s.radius, c.truth.radius, 1e-2) << c.m;
		EXPECT_LT(r.rms, 0.05) << c.m;
		EXPECT_GT(r.cov[0], 0) << c.m;
		if (c.m == BLOBFIT_PAIR) {
			EXPECT_NEAR(r.s.x2, c.truth.x2, 2e-3);
			EXPECT_NEAR(r.s.y2, c.truth.y2, 2e-3);
			EXPECT_NEAR(r.s.overlap, c.truth.overlap, 0.05);
		}
	}
	blobfit_result r;
	blobfit_state bad = cases[0].seed;
	EXPECT_EQ(blobfit_run(&px, (blobfit_model)7, &bad, 10, &r), -EINVAL);
	EXPECT_EQ(blobfit_run(&px, BLOBFIT_DISC, &bad, 0, &r), -EINVAL);
	bad.radius = -1;
	EXPECT_EQ(blobfit_run(&px, BLOBFIT_DISC, &bad, 10, &r), -EDOM);
	px.n = 5;
	EXPECT_EQ(blobfit_run(&px, BLOBFIT_DISC, &cases[0].seed, 10, &r), -EINVAL);
}

// Arbitrary frames (noise, salt, flat grey, random discs) with the fit on
// and tiny output capacities: never more blobs than the capacity, every
// centroid and covariance finite and near the frame.
TEST(Blob, FitSurvivesArbitraryFrames)
{
	const int w = 97, h = 61;
	blob_params bp;
	blob_params_default(&bp);
	bp.min_roundness = 0;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, w, h), 0);
	std::vector<uint8_t> img(w * h);
	sim_rng rng;
	sim_rng_seed(&rng, 2027);
	blob out[8];
	long total = 0;
	for (int it = 0; it < 2000; it++) {
		int mode = it % 4;
		for (auto &p : img) {
			uint64_t r = sim_rng_next(&rng);
			p = mode == 0 ? (uint8_t)r : mode == 1 ? ((r & 7) == 0 ? 255 : (uint8_t)(r & 15))
				       : mode == 2 ? (uint8_t)(40 + r % 60) : (uint8_t)(r % 4);
		}
		if (mode == 3)
			for (int k = 0; k < 6; k++) {
				int cx = (int)(sim_rng_next(&rng) % w), cy = (int)(sim_rng_next(&rng) % h);
				int rr = 1 + (int)(sim_rng_next(&rng) % 5), v = 200 + (int)(sim_rng_next(&rng) % 56);
				for (int y = cy - rr; y <= cy + rr; y++)
					for (int x = cx - rr; x <= cx + rr; x++)
						if (x >= 0 && y >= 0 && x < w && y < h &&
						    (x - cx) * (x - cx) + (y - cy) * (y - cy) <= rr * rr)
							img[y * w + x] = (uint8_t)v;
			}
		size_t cap = (size_t)(it % 7) + 1;
		int n = blob_extract(ex, img.data(), w, nullptr, out, cap);
		if (n < 0)
			continue;
		ASSERT_LE((size_t)n, cap);
		for (int i = 0; i < n; i++) {
			ASSERT_TRUE(std::isfinite(out[i].x) && std::isfinite(out[i].y)) << it;
			ASSERT_TRUE(std::isfinite(out[i].cov[0]) && std::isfinite(out[i].cov[2])) << it;
			ASSERT_GT(out[i].x, -10);
			ASSERT_LT(out[i].x, w + 10);
			ASSERT_GT(out[i].y, -10);
			ASSERT_LT(out[i].y, h + 10);
		}
		total += n;
	}
	EXPECT_GT(total, 1000);
	blob_extractor_destroy(ex);
}

} // namespace
