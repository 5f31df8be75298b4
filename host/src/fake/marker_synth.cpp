#include "fake/marker_synth.hpp"

#include <cmath>

#include "solve/rigid_fit.hpp"

namespace doppel::fake {

using model::Vec3;

MarkerSynth::MarkerSynth(solve::MarkerSet set, SynthOptions options)
    : set_(std::move(set)), options_(options), rng_(options.seed),
      occludedUntil_(set_.markers.size(), -1e300)
{
}

solve::MarkerFrame MarkerSynth::frame(const model::Pose &pose, int64_t frameNumber, double t)
{
	solve::MarkerFrame f;
	f.frame = frameNumber;
	f.t = t;
	for (const auto &b : options_.blackouts)
		if (t >= b[0] && t < b[1])
			return f; // nothing seen (the random stream is not advanced)
	std::normal_distribution<double> noise(0.0, options_.noiseMm * 1e-3);
	std::uniform_real_distribution<double> uni(0.0, 1.0);
	const double frameDt = 1.0 / 120.0;
	std::vector<bool> visible(set_.markers.size(), false);
	std::vector<Vec3> where(set_.markers.size());
	for (size_t i = 0; i < set_.markers.size(); ++i) {
		const solve::MarkerDef &m = set_.markers[i];
		Vec3 p = pose.position[m.segment] + pose.rotation[m.segment] * m.offsetInSegment;
		// Draw every random number every frame, so a change in one option
		// does not reshuffle the others.
		Vec3 n(noise(rng_), noise(rng_), noise(rng_));
		double drop = uni(rng_), occ = uni(rng_);
		if (options_.occlusionRate > 0.0 && occ < options_.occlusionRate * frameDt)
			occludedUntil_[i] = t + options_.occlusionSeconds;
		if (drop < options_.dropout || t < occludedUntil_[i])
			continue;
		visible[i] = true;
		where[i] = p + (options_.noiseMm > 0.0 ? n : Vec3(0.0));
		solve::ObservedMarker om;
		om.trackId = static_cast<int>(i) + 1;
		om.marker = static_cast<int>(i);
		om.position = where[i];
		om.cameras = options_.cameras;
		om.residualMm = options_.noiseMm;
		f.markers.push_back(om);
	}
	for (size_t c = 0; c < set_.clusters.size(); ++c) {
		const solve::Cluster &cl = set_.clusters[c];
		std::vector<Vec3> local, world;
		bool all = true;
		for (int mi : cl.markers) {
			if (!visible[mi]) {
				all = false;
				break;
			}
			local.push_back(set_.markers[mi].inCluster);
			world.push_back(where[mi]);
		}
		if (!all)
			continue;
		solve::ObservedSegment s;
		s.cluster = static_cast<int>(c);
		if (!solve::fitRigid(local.data(), world.data(), local.size(), &s.rotation, &s.position))
			continue;
		double sum = 0.0;
		for (size_t k = 0; k < local.size(); ++k) {
			Vec3 r = s.rotation * local[k] + s.position - world[k];
			sum += glm::dot(r, r);
		}
		s.errorMm = 1e3 * std::sqrt(sum / static_cast<double>(local.size()));
		f.segments.push_back(s);
	}
	return f;
}

} // namespace doppel::fake
