#include "solve/shoulder_fit.hpp"

#include <algorithm>
#include <cmath>

#include "solve/percentile.hpp"

namespace doppel::solve {

using model::Vec3;

namespace {

// Solve the symmetric 4x4 system A x = b by Gaussian elimination with
// partial pivoting; false when singular.
bool solve4(double A[4][4], double b[4], double x[4])
{
	for (int c = 0; c < 4; ++c) {
		int p = c;
		for (int r = c + 1; r < 4; ++r)
			if (std::abs(A[r][c]) > std::abs(A[p][c]))
				p = r;
		if (std::abs(A[p][c]) < 1e-12)
			return false;
		std::swap(A[p], A[c]);
		std::swap(b[p], b[c]);
		for (int r = c + 1; r < 4; ++r) {
			double f = A[r][c] / A[c][c];
			for (int k = c; k < 4; ++k)
				A[r][k] -= f * A[c][k];
			b[r] -= f * b[c];
		}
	}
	for (int r = 3; r >= 0; --r) {
		double s = b[r];
		for (int k = r + 1; k < 4; ++k)
			s -= A[r][k] * x[k];
		x[r] = s / A[r][r];
	}
	return true;
}

double rmsOf(const std::vector<Vec3> &pts, const Vec3 &c, double r)
{
	double s = 0.0;
	for (const Vec3 &p : pts) {
		double e = glm::length(p - c) - r;
		s += e * e;
	}
	return pts.empty() ? 0.0 : std::sqrt(s / static_cast<double>(pts.size()));
}

} // namespace

std::optional<SphereFit> fitSphere(const std::vector<Vec3> &pts)
{
	if (pts.size() < 4)
		return std::nullopt;
	// |p|^2 = 2 p.c + k, k = r^2 - |c|^2: linear in (c, k). Centred on the
	// mean for conditioning.
	Vec3 mean(0.0);
	for (const Vec3 &p : pts)
		mean += p;
	mean /= static_cast<double>(pts.size());
	double A[4][4] = {}, b[4] = {};
	for (const Vec3 &p0 : pts) {
		const Vec3 p = p0 - mean;
		const double row[4] = {2.0 * p.x, 2.0 * p.y, 2.0 * p.z, 1.0};
		const double rhs = glm::dot(p, p);
		for (int i = 0; i < 4; ++i) {
			for (int j = 0; j < 4; ++j)
				A[i][j] += row[i] * row[j];
			b[i] += row[i] * rhs;
		}
	}
	double x[4];
	if (!solve4(A, b, x))
		return std::nullopt;
	Vec3 c(x[0], x[1], x[2]);
	double r2 = x[3] + glm::dot(c, c);
	if (!(r2 > 0.0))
		return std::nullopt;
	double r = std::sqrt(r2);
	// Gauss-Newton on the geometric residuals |p - c| - r.
	for (int it = 0; it < 10; ++it) {
		double N[4][4] = {}, g[4] = {};
		for (const Vec3 &p0 : pts) {
			const Vec3 d = p0 - mean - c;
			const double len = glm::length(d);
			if (len < 1e-12)
				continue;
			const Vec3 u = d / len;
			const double J[4] = {-u.x, -u.y, -u.z, -1.0};
			const double e = len - r;
			for (int i = 0; i < 4; ++i) {
				for (int j = 0; j < 4; ++j)
					N[i][j] += J[i] * J[j];
				g[i] -= J[i] * e;
			}
		}
		double dx[4];
		if (!solve4(N, g, dx))
			break;
		c += Vec3(dx[0], dx[1], dx[2]);
		r += dx[3];
		if (std::abs(dx[0]) + std::abs(dx[1]) + std::abs(dx[2]) + std::abs(dx[3]) < 1e-10)
			break;
	}
	if (!(r > 0.0) || !std::isfinite(r))
		return std::nullopt;
	SphereFit f;
	f.centre = c + mean;
	f.radius = r;
	f.rms = rmsOf(pts, f.centre, r);
	f.points = static_cast<int>(pts.size());
	// Covariance: rms^2 (J^T J)^-1, by solving for each unit vector.
	{
		double N[4][4] = {};
		for (const Vec3 &p0 : pts) {
			const Vec3 d = p0 - f.centre;
			const double len = glm::length(d);
			if (len < 1e-12)
				continue;
			const Vec3 u = d / len;
			const double J[4] = {-u.x, -u.y, -u.z, -1.0};
			for (int i = 0; i < 4; ++i)
				for (int j = 0; j < 4; ++j)
					N[i][j] += J[i] * J[j];
		}
		const double dof = std::max(1.0, static_cast<double>(pts.size()) - 4.0);
		const double var = f.rms * f.rms * static_cast<double>(pts.size()) / dof;
		double sig[4];
		for (int k = 0; k < 4; ++k) {
			double A[4][4], e[4] = {0, 0, 0, 0}, x[4];
			for (int i = 0; i < 4; ++i)
				for (int j = 0; j < 4; ++j)
					A[i][j] = N[i][j];
			e[k] = 1.0;
			sig[k] = solve4(A, e, x) ? std::sqrt(std::max(0.0, var * x[k])) : 1e9;
		}
		f.centreSigma = Vec3(sig[0], sig[1], sig[2]);
		f.radiusSigma = sig[3];
	}
	return f;
}

namespace {

// Straight-arm points: reach from centre at least share of the longest
// (98th percentile).
std::vector<Vec3> straightArmPoints(const std::vector<Vec3> &hands, const Vec3 &centre, double share)
{
	std::vector<double> reach;
	reach.reserve(hands.size());
	for (const Vec3 &h : hands)
		reach.push_back(glm::length(h - centre));
	const double longest = percentileOf(reach, 0.98);
	std::vector<Vec3> pts;
	for (size_t i = 0; i < hands.size(); ++i)
		if (reach[i] >= share * longest)
			pts.push_back(hands[i]);
	return pts;
}

// The narrower RMS angular spread (radians) of the directions from centre
// to the points, across their mean direction.
double narrowSpread(const std::vector<Vec3> &pts, const Vec3 &centre)
{
	Vec3 mean(0.0);
	std::vector<Vec3> dirs;
	for (const Vec3 &p : pts) {
		dirs.push_back(glm::normalize(p - centre));
		mean += dirs.back();
	}
	if (glm::length(mean) < 1e-9)
		return 0.0;
	mean = glm::normalize(mean);
	const Vec3 e1 = glm::normalize(glm::cross(mean, std::abs(mean.y) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0)));
	const Vec3 e2 = glm::cross(mean, e1);
	double a = 0.0, b = 0.0, c = 0.0;
	for (const Vec3 &d : dirs) {
		const double u = glm::dot(d, e1), v = glm::dot(d, e2);
		a += u * u;
		b += u * v;
		c += v * v;
	}
	const double n = static_cast<double>(dirs.size());
	a /= n;
	b /= n;
	c /= n;
	// Smaller eigenvalue of the 2x2 covariance across the mean direction.
	const double narrow = 0.5 * (a + c) - std::sqrt(0.25 * (a - c) * (a - c) + b * b);
	return std::sqrt(std::max(0.0, narrow));
}

// RMS distance (metres) of the points from their best-fit plane: a ring
// of points (circles of one size) lies in a plane, and a sphere through a
// circle is not unique.
double outOfPlane(const std::vector<Vec3> &pts)
{
	Vec3 mean(0.0);
	for (const Vec3 &p : pts)
		mean += p;
	mean /= static_cast<double>(pts.size());
	model::Mat3 cov(0.0);
	for (const Vec3 &p : pts)
		cov += glm::outerProduct(p - mean, p - mean);
	cov /= static_cast<double>(pts.size());
	// Smallest eigenvalue of the symmetric 3x3 (trigonometric solution).
	const double p1 = cov[0][1] * cov[0][1] + cov[0][2] * cov[0][2] + cov[1][2] * cov[1][2];
	const double q = (cov[0][0] + cov[1][1] + cov[2][2]) / 3.0;
	const double p2 = (cov[0][0] - q) * (cov[0][0] - q) + (cov[1][1] - q) * (cov[1][1] - q) +
			  (cov[2][2] - q) * (cov[2][2] - q) + 2.0 * p1;
	const double pp = std::sqrt(p2 / 6.0);
	if (pp < 1e-15)
		return std::sqrt(std::max(0.0, q));
	const model::Mat3 B = (cov - q * model::Mat3(1.0)) * (1.0 / pp);
	const double r = std::clamp(0.5 * glm::determinant(B), -1.0, 1.0);
	const double phi = std::acos(r) / 3.0;
	const double smallest = q + 2.0 * pp * std::cos(phi + 2.0 * M_PI / 3.0);
	return std::sqrt(std::max(0.0, smallest));
}

} // namespace

ShoulderFitOptions hipFitOptions()
{
	ShoulderFitOptions o;
	o.straightShare = 0.97;
	o.minSpread = 0.06;
	o.minDepth = 0.01;
	o.maxRms = 0.012;
	o.maxFromPrior = 0.15;
	return o;
}

std::optional<SphereFit> fitShoulderCentre(const std::vector<Vec3> &hands, const Vec3 &prior,
					   const ShoulderFitOptions &o)
{
	if (static_cast<int>(hands.size()) < o.minPoints)
		return std::nullopt;
	// Select the straight-arm points loosely from the prior's centre (one a
	// few centimetres off changes the reach by several per cent across the
	// sphere), fit, and select again strictly from the fitted centre.
	Vec3 centre = prior;
	std::optional<SphereFit> fit;
	for (int pass = 0; pass < 2; ++pass) {
		const double share = pass == 0 ? std::min(o.straightShare, o.firstPassShare) : o.straightShare;
		std::vector<Vec3> pts = straightArmPoints(hands, centre, share);
		// The spread and depth are judged on the final selection: from a
		// prior a few centimetres off, the loose first one can look narrow.
		if (static_cast<int>(pts.size()) < o.minPoints ||
		    (pass == 1 && (narrowSpread(pts, centre) < o.minSpread || outOfPlane(pts) < o.minDepth)))
			return std::nullopt;
		// Fit; drop points well inside (a bent elbow), refit.
		for (int round = 0; round < 3; ++round) {
			fit = fitSphere(pts);
			if (!fit)
				return std::nullopt;
			std::vector<Vec3> kept;
			for (const Vec3 &p : pts)
				if (glm::length(p - fit->centre) - fit->radius > -0.015)
					kept.push_back(p);
			if (kept.size() == pts.size() || static_cast<int>(kept.size()) < o.minPoints)
				break;
			pts.swap(kept);
		}
		if (glm::length(fit->centre - prior) > o.maxFromPrior)
			return std::nullopt;
		centre = fit->centre;
	}
	if (!fit || fit->points < o.minPoints || fit->rms > o.maxRms)
		return std::nullopt;
	return fit;
}

} // namespace doppel::solve
