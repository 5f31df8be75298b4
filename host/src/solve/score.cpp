#include "solve/score.hpp"

#include <algorithm>
#include <cmath>

namespace doppel::solve {

using model::Mat3;
using model::Quat;
using model::Vec3;

namespace {

bool finite(const Vec3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const Quat &q)
{
	return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
}

// Invert the symmetric positive 6x6 matrix M in place (Gauss-Jordan with
// partial pivoting); false when (numerically) singular relative to its
// largest diagonal entry.
bool invert6(double M[6][6])
{
	double I[6][6] = {};
	double scale = 0.0;
	for (int i = 0; i < 6; ++i) {
		I[i][i] = 1.0;
		scale = std::max(scale, std::abs(M[i][i]));
	}
	if (!(scale > 0.0))
		return false;
	for (int c = 0; c < 6; ++c) {
		int p = c;
		for (int r = c + 1; r < 6; ++r)
			if (std::abs(M[r][c]) > std::abs(M[p][c]))
				p = r;
		if (std::abs(M[p][c]) < 1e-9 * scale)
			return false;
		std::swap(M[p], M[c]);
		std::swap(I[p], I[c]);
		const double d = M[c][c];
		for (int k = 0; k < 6; ++k) {
			M[c][k] /= d;
			I[c][k] /= d;
		}
		for (int r = 0; r < 6; ++r) {
			if (r == c)
				continue;
			const double f = M[r][c];
			if (f == 0.0)
				continue;
			for (int k = 0; k < 6; ++k) {
				M[r][k] -= f * M[c][k];
				I[r][k] -= f * I[c][k];
			}
		}
	}
	for (int i = 0; i < 6; ++i)
		for (int j = 0; j < 6; ++j)
			M[i][j] = I[i][j];
	return true;
}

// Largest eigenvalue of a symmetric 3x3 matrix (trigonometric solution).
double largestEigen(const double S[3][3])
{
	const double p1 = S[0][1] * S[0][1] + S[0][2] * S[0][2] + S[1][2] * S[1][2];
	const double q = (S[0][0] + S[1][1] + S[2][2]) / 3.0;
	const double p2 = (S[0][0] - q) * (S[0][0] - q) + (S[1][1] - q) * (S[1][1] - q) +
			  (S[2][2] - q) * (S[2][2] - q) + 2.0 * p1;
	const double p = std::sqrt(p2 / 6.0);
	if (p < 1e-300)
		return q;
	Mat3 B(0.0);
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			B[j][i] = (S[i][j] - (i == j ? q : 0.0)) / p;
	const double r = std::clamp(0.5 * glm::determinant(B), -1.0, 1.0);
	return q + 2.0 * p * std::cos(std::acos(r) / 3.0);
}

} // namespace

std::optional<CentreOfRotation> scoreCentre(const std::vector<RigidPose> &a, const std::vector<RigidPose> &b,
					    int minFrames)
{
	const size_t n = std::min(a.size(), b.size());
	if (static_cast<int>(n) < std::max(minFrames, 3))
		return std::nullopt;
	// Normal equations of [R_a  -R_b] [c_a; c_b] = t_b - t_a, positions
	// taken relative to the mean of t_a for conditioning (it cancels).
	Vec3 origin(0.0);
	for (size_t i = 0; i < n; ++i) {
		if (!finite(a[i].position) || !finite(b[i].position) || !finite(a[i].rotation) || !finite(b[i].rotation))
			return std::nullopt;
		origin += a[i].position;
	}
	origin /= static_cast<double>(n);
	Mat3 cross(0.0); // sum R_a^T R_b
	Vec3 ga(0.0), gb(0.0);
	for (size_t i = 0; i < n; ++i) {
		const Mat3 Ra = glm::mat3_cast(glm::normalize(a[i].rotation));
		const Mat3 Rb = glm::mat3_cast(glm::normalize(b[i].rotation));
		cross += glm::transpose(Ra) * Rb;
		const Vec3 d = (b[i].position - origin) - (a[i].position - origin);
		ga += glm::transpose(Ra) * d;
		gb -= glm::transpose(Rb) * d;
	}
	const double N = static_cast<double>(n);
	double M[6][6] = {};
	for (int i = 0; i < 3; ++i) {
		M[i][i] = N;
		M[i + 3][i + 3] = N;
		for (int j = 0; j < 3; ++j) {
			// glm is column-major: cross[col][row].
			M[i][j + 3] = -cross[j][i];
			M[j + 3][i] = -cross[j][i];
		}
	}
	if (!invert6(M))
		return std::nullopt;
	const double g[6] = {ga.x, ga.y, ga.z, gb.x, gb.y, gb.z};
	double x[6];
	for (int i = 0; i < 6; ++i) {
		x[i] = 0.0;
		for (int j = 0; j < 6; ++j)
			x[i] += M[i][j] * g[j];
	}
	CentreOfRotation c;
	c.inA = Vec3(x[0], x[1], x[2]);
	c.inB = Vec3(x[3], x[4], x[5]);
	// Sandwich (heteroscedasticity-robust) covariance: the residuals grow
	// with the clusters' rotation noise times the lever arm, in directions
	// that depend on the pose, so the plain residual variance times the
	// inverse normal matrix understates it (by 2-3 times on noisy clusters).
	double ssr = 0.0;
	double meat[6][6] = {};
	Quat mean(0.0, 0.0, 0.0, 0.0);
	std::vector<Quat> rel(n);
	for (size_t i = 0; i < n; ++i) {
		const Vec3 e = (a[i].rotation * c.inA + a[i].position) - (b[i].rotation * c.inB + b[i].position);
		ssr += glm::dot(e, e);
		// g = A_i^T e with A_i = [R_a, -R_b].
		const Vec3 ga_i = glm::conjugate(a[i].rotation) * e, gb_i = -(glm::conjugate(b[i].rotation) * e);
		const double g[6] = {ga_i.x, ga_i.y, ga_i.z, gb_i.x, gb_i.y, gb_i.z};
		for (int r = 0; r < 6; ++r)
			for (int k = 0; k < 6; ++k)
				meat[r][k] += g[r] * g[k];
		rel[i] = glm::normalize(glm::conjugate(a[i].rotation) * b[i].rotation);
		if (glm::dot(rel[i], rel[0]) < 0.0)
			rel[i] = -rel[i];
		mean += rel[i];
	}
	c.rms = std::sqrt(ssr / N);
	// cov = M^-1 meat M^-1, with the small-sample factor n / (n - 6/3).
	double cov[6][6];
	for (int r = 0; r < 6; ++r)
		for (int k = 0; k < 6; ++k) {
			double acc = 0.0;
			for (int p = 0; p < 6; ++p)
				for (int q = 0; q < 6; ++q)
					acc += M[r][p] * meat[p][q] * M[q][k];
			cov[r][k] = acc * N / std::max(1.0, N - 2.0);
		}
	double worst = 0.0;
	for (int block = 0; block < 2; ++block) {
		double S[3][3];
		for (int i = 0; i < 3; ++i)
			for (int j = 0; j < 3; ++j)
				S[i][j] = cov[3 * block + i][3 * block + j];
		worst = std::max(worst, largestEigen(S));
	}
	c.sigma = std::sqrt(std::max(0.0, worst));
	if (glm::length(mean) > 1e-12) {
		mean = glm::normalize(mean);
		std::vector<double> ang;
		ang.reserve(n);
		for (const Quat &q : rel) {
			const double w = std::min(1.0, std::abs(glm::dot(mean, q)));
			ang.push_back(2.0 * std::acos(w) * 180.0 / M_PI);
		}
		// The 90th percentile: a few noisy frames do not make a range.
		std::sort(ang.begin(), ang.end());
		c.rangeDegrees = ang[static_cast<size_t>(0.9 * static_cast<double>(n - 1))];
	}
	c.frames = static_cast<int>(n);
	if (!finite(c.inA) || !finite(c.inB) || !std::isfinite(c.sigma))
		return std::nullopt;
	return c;
}

} // namespace doppel::solve
