// Blob centroids under booth conditions (issue 15), on frames from a renderer
// that is NOT the fit's model and not firmware/src/sim either:
//  - discs (or unions of discs: a nearer marker hides a farther one, light
//    does not add) minus occluding bars, point-sampled on a 1/6 px grid;
//  - a Gaussian core PSF on that grid, then a centre-weighted pixel
//    response (not a box), then 4 % crosstalk to each 4-neighbour;
//  - a background with a gentle gradient, read noise plus shot noise,
//    rounding and clamping to 8 bits.
// The blob fit assumes an erf-edge disc, a box pixel and a flat background.
// Its accuracy is compared with a slow reference fit on the same images: an
// area-sampled (4 x 4 per pixel) disc with Gaussian blur on a flat
// background, all six parameters free, Levenberg-Marquardt to convergence.
// The blob parameters were set on firmware/src/sim scenes (test_blob.cpp,
// the booth); these scenes are held out and only reported against.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

extern "C" {
#include "sim/sim.h"
#include "vision/blob.h"
}

namespace {

constexpr int W = 640, H = 480, SS = 6; // frame; grid cells per pixel axis

struct Disc {
	double x, y, r;
};

struct Bar { // a dark occluder in front: the half-plane n.p > c, |t.p - t0| < len
	bool on = false;
	double nx = 0, ny = 0, c = 0;
};

struct Optics {
	double core = 0.5;       // PSF core sigma, px
	double read_noise = 4;   // DN
	double shot = 0.3;       // DN^2 per DN of signal
	double background = 6;   // DN at the frame centre
	double gradient = 0.004; // DN per px, along x
	double crosstalk = 0.04; // to each 4-neighbour
};

class Renderer {
public:
	explicit Renderer(const Optics &o) : o_(o), acc_(W * H, 0.0f)
	{
		sim_rng_seed(&rng_, 77);
	}

	// Adds a group of markers of one brightness (a union: overlaps do not
	// add), with an optional bar in front, to the light accumulator.
	void add(const std::vector<Disc> &d, double peak, const Bar &bar)
	{
		double reach = 3.5 * o_.core + 2;
		double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
		for (auto &k : d) {
			x0 = std::min(x0, k.x - k.r - reach);
			y0 = std::min(y0, k.y - k.r - reach);
			x1 = std::max(x1, k.x + k.r + reach);
			y1 = std::max(y1, k.y + k.r + reach);
		}
		int px0 = (int)std::floor(x0), py0 = (int)std::floor(y0);
		int pw = (int)std::ceil(x1) - px0 + 1, ph = (int)std::ceil(y1) - py0 + 1;
		int gw = pw * SS, gh = ph * SS;
		std::vector<float> g(gw * gh), t(gw * gh);
		// Cell (i, j) centre: pixel px0 - 0.5 + (i + 0.5) / SS.
		for (int j = 0; j < gh; j++)
			for (int i = 0; i < gw; i++) {
				double x = px0 - 0.5 + (i + 0.5) / SS, y = py0 - 0.5 + (j + 0.5) / SS;
				bool lit = false;
				for (auto &k : d)
					lit |= (x - k.x) * (x - k.x) + (y - k.y) * (y - k.y) < k.r * k.r;
				if (bar.on && bar.nx * x + bar.ny * y > bar.c)
					lit = false;
				g[j * gw + i] = lit ? 1.0f : 0.0f;
			}
		// Separable Gaussian core.
		int kr = (int)std::ceil(3.5 * o_.core * SS);
		std::vector<float> ker(2 * kr + 1);
		double ks = 0;
		for (int k = -kr; k <= kr; k++)
			ks += ker[k + kr] = (float)std::exp(-0.5 * (k / (o_.core * SS)) * (k / (o_.core * SS)));
		for (auto &k : ker)
			k = (float)(k / ks);
		for (int j = 0; j < gh; j++)
			for (int i = 0; i < gw; i++) {
				float s = 0;
				for (int k = -kr; k <= kr; k++)
					if (i + k >= 0 && i + k < gw)
						s += ker[k + kr] * g[j * gw + i + k];
				t[j * gw + i] = s;
			}
		for (int j = 0; j < gh; j++)
			for (int i = 0; i < gw; i++) {
				float s = 0;
				for (int k = -kr; k <= kr; k++)
					if (j + k >= 0 && j + k < gh)
						s += ker[k + kr] * t[(j + k) * gw + i];
				g[j * gw + i] = s;
			}
		// Centre-weighted pixel response: weight 1 - 0.6 |offset| per axis.
		double wsum = 0;
		std::vector<double> wr(SS);
		for (int k = 0; k < SS; k++) {
			double off = std::fabs((k + 0.5) / SS - 0.5) * 2; // 0 centre .. 1 edge
			wr[k] = 1 - 0.6 * off;
		}
		for (int a = 0; a < SS; a++)
			for (int b = 0; b < SS; b++)
				wsum += wr[a] * wr[b];
		for (int py = 0; py < ph; py++)
			for (int px = 0; px < pw; px++) {
				int fx = px0 + px, fy = py0 + py;
				if (fx < 0 || fy < 0 || fx >= W || fy >= H)
					continue;
				double s = 0;
				for (int b = 0; b < SS; b++)
					for (int a = 0; a < SS; a++)
						s += wr[a] * wr[b] * g[(py * SS + b) * gw + px * SS + a];
				acc_[fy * W + fx] += (float)(peak * s / wsum);
			}
	}

	// Crosstalk, background, noise, 8 bits; clears the accumulator.
	void finish(std::vector<uint8_t> &img)
	{
		img.assign(W * H, 0);
		for (int y = 0; y < H; y++)
			for (int x = 0; x < W; x++) {
				double s = acc_[y * W + x] * (1 - 4 * o_.crosstalk);
				if (x > 0) s += o_.crosstalk * acc_[y * W + x - 1];
				if (x < W - 1) s += o_.crosstalk * acc_[y * W + x + 1];
				if (y > 0) s += o_.crosstalk * acc_[(y - 1) * W + x];
				if (y < H - 1) s += o_.crosstalk * acc_[(y + 1) * W + x];
				double v = o_.background + o_.gradient * (x - W / 2) + s;
				v += std::sqrt(o_.read_noise * o_.read_noise + o_.shot * std::max(s, 0.0)) *
				     sim_rng_gauss(&rng_);
				img[y * W + x] = (uint8_t)std::clamp(std::lround(v), 0L, 255L);
			}
		std::fill(acc_.begin(), acc_.end(), 0.0f);
	}

	sim_rng rng_;

private:
	Optics o_;
	std::vector<float> acc_;
};

// Reference: area-sampled (4 x 4) erf-edge disc, blur, flat background;
// x, y, A, R, s, B free; LM with analytic derivatives, to convergence.
struct RefFit {
	double p[6]; // x, y, A, R, s, B
};

bool reference_fit(const std::vector<uint8_t> &img, const blob &b, double seed_r, RefFit &f)
{
	int x0 = std::max(0, (int)b.x0 - 3), y0 = std::max(0, (int)b.y0 - 3);
	int x1 = std::min(W - 1, (int)b.x1 + 3), y1 = std::min(H - 1, (int)b.y1 + 3);
	double p[6] = { b.x, b.y, (double)b.peak - 6, seed_r, 0.6, 6 };
	auto eval = [&](const double *q, double *JtJ, double *Jtr) {
		double cost = 0;
		std::fill(JtJ, JtJ + 36, 0.0);
		std::fill(Jtr, Jtr + 6, 0.0);
		for (int y = y0; y <= y1; y++)
			for (int x = x0; x <= x1; x++) {
				double m = 0, J[6] = { 0 };
				for (int sj = 0; sj < 4; sj++)
					for (int si = 0; si < 4; si++) {
						double dx = x - 0.5 + (si + 0.5) / 4 - q[0];
						double dy = y - 0.5 + (sj + 0.5) / 4 - q[1];
						double d = std::sqrt(dx * dx + dy * dy) + 1e-12, u = (d - q[3]) / q[4];
						double e = 0.5 * std::erfc(u / std::sqrt(2.0));
						double phi = std::exp(-0.5 * u * u) / std::sqrt(2 * M_PI);
						double gdd = q[2] * phi / q[4];
						m += q[2] * e / 16;
						J[0] += gdd * dx / d / 16;
						J[1] += gdd * dy / d / 16;
						J[2] += e / 16;
						J[3] += gdd / 16;
						J[4] += gdd * u / 16;
					}
				m += q[5];
				J[5] = 1;
				double r = img[y * W + x] - m;
				cost += r * r;
				for (int a = 0; a < 6; a++) {
					Jtr[a] += J[a] * r;
					for (int c = 0; c < 6; c++)
						JtJ[a * 6 + c] += J[a] * J[c];
				}
			}
		return cost;
	};
	double JtJ[36], Jtr[6], lambda = 1e-3;
	double cost = eval(p, JtJ, Jtr);
	for (int it = 0; it < 50; it++) {
		double A[36], x[6], q[6], JtJn[36], Jtrn[6];
		for (int k = 0; k < 36; k++)
			A[k] = JtJ[k];
		for (int k = 0; k < 6; k++)
			A[k * 7] *= 1 + lambda, x[k] = Jtr[k];
		// Gaussian elimination with partial pivoting.
		for (int c = 0; c < 6; c++) {
			int piv = c;
			for (int r = c + 1; r < 6; r++)
				if (std::fabs(A[r * 6 + c]) > std::fabs(A[piv * 6 + c]))
					piv = r;
			for (int k = 0; k < 6; k++)
				std::swap(A[c * 6 + k], A[piv * 6 + k]);
			std::swap(x[c], x[piv]);
			if (std::fabs(A[c * 6 + c]) < 1e-30)
				return false;
			for (int r = c + 1; r < 6; r++) {
				double f = A[r * 6 + c] / A[c * 6 + c];
				for (int k = c; k < 6; k++)
					A[r * 6 + k] -= f * A[c * 6 + k];
				x[r] -= f * x[c];
			}
		}
		for (int c = 5; c >= 0; c--) {
			for (int k = c + 1; k < 6; k++)
				x[c] -= A[c * 6 + k] * x[k];
			x[c] /= A[c * 6 + c];
		}
		for (int k = 0; k < 6; k++)
			q[k] = p[k] + x[k];
		q[3] = std::max(q[3], 0.2);
		q[4] = std::max(q[4], 0.1);
		double cn = eval(q, JtJn, Jtrn);
		if (cn <= cost) {
			bool done = std::fabs(x[0]) + std::fabs(x[1]) < 1e-6;
			std::copy(q, q + 6, p);
			std::copy(JtJn, JtJn + 36, JtJ);
			std::copy(Jtrn, Jtrn + 6, Jtr);
			cost = cn;
			lambda *= 0.3;
			if (done)
				break;
		} else {
			lambda *= 10;
		}
	}
	std::copy(p, p + 6, f.p);
	return std::isfinite(p[0]) && std::hypot(p[0] - b.x, p[1] - b.y) < 2;
}

struct Scene {
	const char *legend;
	double rmin, rmax, pmin, pmax;
	Optics o;
	double max_ratio; // ours / reference
};

// Nearest blob to (x, y) within gate, or -1.
int nearest(const std::vector<blob> &b, int n, double x, double y, double gate)
{
	int best = -1;
	double bd = gate;
	for (int i = 0; i < n; i++) {
		double d = std::hypot(b[i].x - x, b[i].y - y);
		if (d < bd)
			bd = d, best = i;
	}
	return best;
}

void PrintTo(const Scene &s, std::ostream *os) { *os << s.legend; }

class HardCentroids : public ::testing::TestWithParam<Scene> {};

TEST_P(HardCentroids, WithinFifteenPercentOfTheReferenceFitAndNoFalseBlobs)
{
	const Scene &sc = GetParam();
	Renderer rd(sc.o);
	sim_rng rng;
	sim_rng_seed(&rng, 2026);
	blob_params bp;
	blob_params_default(&bp);
	bp.max_blobs = 1024;
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	std::vector<uint8_t> img;
	std::vector<blob> out(1024);
	double se_ours = 0, se_ref = 0, se_cen = 0;
	int found = 0, truth = 0, reffits = 0, extra = 0;
	for (int frame = 0; frame < 4; frame++) {
		std::vector<Disc> d;
		for (int gy = 30; gy < H - 30; gy += 40)
			for (int gx = 30; gx < W - 30; gx += 40) {
				Disc k{ gx + sim_rng_uniform(&rng), gy + sim_rng_uniform(&rng),
					sc.rmin + (sc.rmax - sc.rmin) * sim_rng_uniform(&rng) };
				rd.add({ k }, sc.pmin + (sc.pmax - sc.pmin) * sim_rng_uniform(&rng), Bar{});
				d.push_back(k);
			}
		rd.finish(img);
		int n = blob_extract(ex, img.data(), W, nullptr, out.data(), out.size());
		ASSERT_GE(n, 0);
		std::vector<int> used(n, 0);
		for (auto &k : d) {
			truth++;
			int i = nearest(out, n, k.x, k.y, 1.0);
			if (i < 0 || used[i])
				continue;
			used[i] = 1;
			found++;
			se_ours += std::pow(out[i].x - k.x, 2) + std::pow(out[i].y - k.y, 2);
			RefFit f;
			if (reference_fit(img, out[i], std::max(out[i].radius, 1.0f), f)) {
				reffits++;
				se_ref += std::pow(f.p[0] - k.x, 2) + std::pow(f.p[1] - k.y, 2);
			}
		}
		for (int i = 0; i < n; i++)
			extra += !used[i];
		// The window centroid alone (today's fast path) for comparison.
		blob_params cp = bp;
		cp.fit = 0;
		blob_extractor *ec = nullptr;
		ASSERT_EQ(blob_extractor_create(&ec, &cp, W, H), 0);
		int nc = blob_extract(ec, img.data(), W, nullptr, out.data(), out.size());
		for (auto &k : d) {
			int i = nearest(out, nc, k.x, k.y, 1.0);
			if (i >= 0)
				se_cen += std::pow(out[i].x - k.x, 2) + std::pow(out[i].y - k.y, 2);
		}
		blob_extractor_destroy(ec);
	}
	// Per-axis RMS, like the figures.
	double ours = std::sqrt(se_ours / (2.0 * found)), ref = std::sqrt(se_ref / (2.0 * reffits));
	double cen = std::sqrt(se_cen / (2.0 * found));
	std::printf("%s: %d/%d found, %d extra; rms per axis: ours %.4f px, reference fit %.4f px "
		    "(ratio %.2f), window centroid %.4f px\n",
		    sc.legend, found, truth, extra, ours, ref, ours / ref, cen);
	EXPECT_EQ(found, truth) << sc.legend;
	EXPECT_EQ(extra, 0) << sc.legend;
	EXPECT_GT(reffits, truth * 9 / 10) << sc.legend;
	EXPECT_LE(ours, sc.max_ratio * ref) << sc.legend;
	blob_extractor_destroy(ex);
}

Optics optics(double noise, double core)
{
	Optics o;
	o.read_noise = noise;
	o.core = core;
	return o;
}

INSTANTIATE_TEST_SUITE_P(
	Booth, HardCentroids,
	::testing::Values(
		Scene{ "sigma 4 DN, r 2-5, peak 150-250", 2, 5, 150, 250, optics(4, 0.5), 1.15 },
		Scene{ "sigma 6 DN, r 2-5, peak 150-250", 2, 5, 150, 250, optics(6, 0.5), 1.15 },
		Scene{ "dim: sigma 3 DN, r 2-4, peak 45-80", 2, 4, 45, 80, optics(3, 0.5), 1.15 },
		Scene{ "small: sigma 4 DN, r 1.5-2, peak 150-250", 1.5, 2, 150, 250, optics(4, 0.5), 1.15 },
		Scene{ "sharp: sigma 4 DN, r 2-4, core 0.3 px", 2, 4, 150, 250, optics(4, 0.3), 1.15 }),
	[](const ::testing::TestParamInfo<Scene> &i) { return std::to_string(i.index); });

// Hidden fraction of a disc behind a chord at signed distance h (in radii)
// from its centre on the hidden side.
double hidden_fraction(double h)
{
	return (std::acos(h) - h * std::sqrt(1 - h * h)) / M_PI;
}

double chord_for_fraction(double f)
{
	double lo = -1, hi = 1;
	for (int i = 0; i < 60; i++) {
		double mid = 0.5 * (lo + hi);
		(hidden_fraction(mid) > f ? lo : hi) = mid;
	}
	return 0.5 * (lo + hi);
}

struct PartialScore {
	int truth = 0, found = 0, fitted = 0, flagged_only = 0, unflagged_bad = 0;
	double se_fit = 0, se_cen = 0;
	int cen_found = 0;
};

// Scores partial markers: each must be found; fitted ones (BLOB_FIT with
// BLOB_PARTIAL) count in the fit RMS, the others must carry BLOB_PARTIAL.
void score_partial(const std::vector<Disc> &d, const std::vector<blob> &out, int n, PartialScore &s)
{
	for (auto &k : d) {
		s.truth++;
		int i = nearest(out, n, k.x, k.y, 0.6 * k.r + 1.0);
		if (i < 0)
			continue;
		s.found++;
		double e2 = std::pow(out[i].x - k.x, 2) + std::pow(out[i].y - k.y, 2);
		if ((out[i].flags & (BLOB_FIT | BLOB_PARTIAL)) == (BLOB_FIT | BLOB_PARTIAL)) {
			s.fitted++;
			s.se_fit += e2;
		} else if (out[i].flags & BLOB_PARTIAL) {
			s.flagged_only++;
		} else if (std::sqrt(e2) > 0.1) {
			s.unflagged_bad++;
		}
	}
}

void score_centroid(const std::vector<Disc> &d, const std::vector<blob> &out, int n, PartialScore &s)
{
	for (auto &k : d) {
		int i = nearest(out, n, k.x, k.y, 0.6 * k.r + 1.5);
		if (i >= 0) {
			s.cen_found++;
			s.se_cen += std::pow(out[i].x - k.x, 2) + std::pow(out[i].y - k.y, 2);
		}
	}
}

void report_partial(const char *legend, const PartialScore &s)
{
	std::printf("%s: %d/%d found, %d fitted (rms %.4f px), %d flagged without a fit, %d unflagged "
		    "> 0.1 px; window centroid rms %.3f px\n",
		    legend, s.found, s.truth, s.fitted, s.fitted ? std::sqrt(s.se_fit / s.fitted) : 0.0,
		    s.flagged_only, s.unflagged_bad, std::sqrt(s.se_cen / std::max(s.cen_found, 1)));
}

TEST(HardPartial, EdgeCutMarkersAreFittedOnTheirVisiblePartOrFlagged)
{
	Optics o = optics(2, 0.5);
	Renderer rd(o);
	sim_rng rng;
	sim_rng_seed(&rng, 31);
	blob_params bp;
	blob_params_default(&bp);
	blob_params cp = bp;
	cp.fit = 0;
	blob_extractor *ex = nullptr, *ec = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	ASSERT_EQ(blob_extractor_create(&ec, &cp, W, H), 0);
	std::vector<uint8_t> img;
	std::vector<blob> out(256);
	PartialScore s;
	for (int frame = 0; frame < 4; frame++) {
		std::vector<Disc> d;
		// Along the four borders, centres 0 .. 0.8 R inside the frame:
		// 25-50 % of each disc is outside.
		for (int side = 0; side < 4; side++)
			for (int k = 0; k < 12; k++) {
				double r = 2 + 2 * sim_rng_uniform(&rng), in = 0.8 * r * sim_rng_uniform(&rng);
				double along = 40 + k * ((side < 2 ? H : W) - 80) / 11.0 + sim_rng_uniform(&rng);
				Disc c{};
				c.r = r;
				if (side == 0) c = Disc{ -0.5 + in, along, r };
				if (side == 1) c = Disc{ W - 0.5 - in, along, r };
				if (side == 2) c = Disc{ along, -0.5 + in, r };
				if (side == 3) c = Disc{ along, H - 0.5 - in, r };
				rd.add({ c }, 150 + 100 * sim_rng_uniform(&rng), Bar{});
				d.push_back(c);
			}
		rd.finish(img);
		int n = blob_extract(ex, img.data(), W, nullptr, out.data(), out.size());
		ASSERT_GE(n, 0);
		score_partial(d, out, n, s);
		n = blob_extract(ec, img.data(), W, nullptr, out.data(), out.size());
		score_centroid(d, out, n, s);
	}
	report_partial("edge-cut, r 2-4, 25-50 % outside, sigma 2 DN", s);
	EXPECT_EQ(s.found, s.truth);
	EXPECT_EQ(s.unflagged_bad, 0);
	EXPECT_GT(s.fitted, s.truth * 8 / 10);
	EXPECT_LE(std::sqrt(s.se_fit / std::max(s.fitted, 1)), 0.1);
	blob_extractor_destroy(ex);
	blob_extractor_destroy(ec);
}

TEST(HardPartial, MarkersBehindADarkBarAreFittedOrFlagged)
{
	Optics o = optics(2, 0.5);
	Renderer rd(o);
	sim_rng rng;
	sim_rng_seed(&rng, 32);
	blob_params bp;
	blob_params_default(&bp);
	blob_params cp = bp;
	cp.fit = 0;
	blob_extractor *ex = nullptr, *ec = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	ASSERT_EQ(blob_extractor_create(&ec, &cp, W, H), 0);
	std::vector<uint8_t> img;
	std::vector<blob> out(256);
	PartialScore s;
	for (int frame = 0; frame < 4; frame++) {
		std::vector<Disc> d;
		for (int gy = 40; gy < H - 40; gy += 50)
			for (int gx = 40; gx < W - 40; gx += 50) {
				Disc k{ gx + sim_rng_uniform(&rng), gy + sim_rng_uniform(&rng),
					2 + 2 * sim_rng_uniform(&rng) };
				double ang = 2 * M_PI * sim_rng_uniform(&rng);
				double f = 0.2 + 0.3 * sim_rng_uniform(&rng); // hidden fraction
				Bar b;
				b.on = true;
				b.nx = std::cos(ang);
				b.ny = std::sin(ang);
				b.c = b.nx * k.x + b.ny * k.y + chord_for_fraction(f) * k.r;
				rd.add({ k }, 150 + 100 * sim_rng_uniform(&rng), b);
				d.push_back(k);
			}
		rd.finish(img);
		int n = blob_extract(ex, img.data(), W, nullptr, out.data(), out.size());
		ASSERT_GE(n, 0);
		score_partial(d, out, n, s);
		n = blob_extract(ec, img.data(), W, nullptr, out.data(), out.size());
		score_centroid(d, out, n, s);
	}
	report_partial("behind a dark bar, r 2-4, 20-50 % hidden, sigma 2 DN", s);
	EXPECT_EQ(s.found, s.truth);
	EXPECT_EQ(s.unflagged_bad, 0);
	EXPECT_LE(std::sqrt(s.se_fit / std::max(s.fitted, 1)), 0.1);
	blob_extractor_destroy(ex);
	blob_extractor_destroy(ec);
}

struct PairCase {
	const char *legend;
	double dmin, dmax;
	double min_both, max_rms; // both found (fraction), rms per axis of the pairs found
};

void PrintTo(const PairCase &c, std::ostream *os) { *os << c.legend; }

class HardPairs : public ::testing::TestWithParam<PairCase> {};

TEST_P(HardPairs, CloseMarkersAreSplit)
{
	const PairCase &pc = GetParam();
	Optics o = optics(1.5, 0.5);
	Renderer rd(o);
	sim_rng rng;
	sim_rng_seed(&rng, 33);
	blob_params bp;
	blob_params_default(&bp);
	blob_extractor *ex = nullptr;
	ASSERT_EQ(blob_extractor_create(&ex, &bp, W, H), 0);
	std::vector<uint8_t> img;
	std::vector<blob> out(512);
	int pairs = 0, both = 0, within = 0, markers = 0;
	double se = 0;
	for (int frame = 0; frame < 4; frame++) {
		std::vector<std::pair<Disc, Disc>> d;
		for (int gy = 30; gy < H - 30; gy += 40)
			for (int gx = 30; gx < W - 30; gx += 40) {
				double ang = M_PI * sim_rng_uniform(&rng);
				double sep = pc.dmin + (pc.dmax - pc.dmin) * sim_rng_uniform(&rng);
				double cx = gx + sim_rng_uniform(&rng), cy = gy + sim_rng_uniform(&rng);
				double r = 1.8 + 0.4 * sim_rng_uniform(&rng);
				Disc a{ cx + 0.5 * sep * std::cos(ang), cy + 0.5 * sep * std::sin(ang), r };
				Disc b{ cx - 0.5 * sep * std::cos(ang), cy - 0.5 * sep * std::sin(ang),
					r * (0.95 + 0.1 * sim_rng_uniform(&rng)) };
				rd.add({ a, b }, 200 + 30 * sim_rng_uniform(&rng), Bar{});
				d.push_back({ a, b });
			}
		rd.finish(img);
		int n = blob_extract(ex, img.data(), W, nullptr, out.data(), out.size());
		ASSERT_GE(n, 0);
		for (auto &p : d) {
			pairs++;
			int i = nearest(out, n, p.first.x, p.first.y, 0.5);
			int j = nearest(out, n, p.second.x, p.second.y, 0.5);
			if (i < 0 || j < 0 || i == j)
				continue;
			both++;
			for (auto [k, t] : { std::pair<int, Disc>{ i, p.first }, { j, p.second } }) {
				double e2 = std::pow(out[k].x - t.x, 2) + std::pow(out[k].y - t.y, 2);
				se += e2;
				markers++;
				within += std::sqrt(e2) <= 0.05;
			}
		}
	}
	double rms = std::sqrt(se / std::max(2 * markers, 1));
	std::printf("%s: both found in %d/%d (%.1f %%), rms per axis %.4f px, %.1f %% within 0.05 px\n",
		    pc.legend, both, pairs, 100.0 * both / pairs, rms, 100.0 * within / std::max(markers, 1));
	EXPECT_GE((double)both / pairs, pc.min_both) << pc.legend;
	EXPECT_LE(rms, pc.max_rms) << pc.legend;
	blob_extractor_destroy(ex);
}

INSTANTIATE_TEST_SUITE_P(
	Booth, HardPairs,
	::testing::Values(PairCase{ "pairs 2-3 px apart, r 1.8-2.2, sigma 1.5 DN", 2, 3, 0.95, 0.05 },
			  PairCase{ "pairs 3-4 px apart, r 1.8-2.2, sigma 1.5 DN", 3, 4, 0.95, 0.05 },
			  PairCase{ "pairs 1-2 px apart (reported), r 1.8-2.2, sigma 1.5 DN", 1, 2, 0.0, 1.0 }),
	[](const ::testing::TestParamInfo<PairCase> &i) { return std::to_string(i.index); });

} // namespace
