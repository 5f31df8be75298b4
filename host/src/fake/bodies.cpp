#include "fake/bodies.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>

#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/json_util.hpp"

namespace doppel::fake {

using namespace model;

namespace {

// Scales every offset and tip of a skeleton by k.
void scaleSkeleton(Skeleton &s, double k)
{
	for (int i = 0; i < kSegmentCount; ++i) {
		s.offset[i] *= k;
		s.tip[i] *= k;
	}
}

// Rebuilds the tips of chain segments from their children's origins (as
// makeSkeleton does).
void chainTips(Skeleton &s)
{
	s.tip[kPelvis] = s.offset[kLThigh] * Vec3(0.0, 1.0, 1.0);
	s.tip[kAbdomen] = s.offset[kChest];
	s.tip[kChest] = s.offset[kHead];
	s.tip[kLClavicle] = s.offset[kLUpperArm];
	s.tip[kRClavicle] = s.offset[kRUpperArm];
	for (int side = 0; side < 2; ++side) {
		const int ua = kLUpperArm + 4 * side, th = kLThigh + 4 * side;
		s.tip[ua] = s.offset[ua + 1];
		s.tip[ua + 1] = s.offset[ua + 2];
		s.tip[th] = s.offset[th + 1];
		s.tip[th + 1] = s.offset[th + 2];
		s.tip[th + 2] = s.offset[th + 3];
	}
}

} // namespace

double standingStature(const Skeleton &s)
{
	// As doppel-fake stands a body: each leg straight under its hip (the
	// bones' lengths, whatever angle the rest pose gives them), the toe
	// joint on the floor, the trunk and head as in the rest pose; the two
	// sides averaged.
	double legs = 0.0;
	for (int side = 0; side < 2; ++side) {
		const int th = kLThigh + 4 * side;
		legs += 0.5 * (-s.offset[th].y + glm::length(s.offset[th + 1]) + glm::length(s.offset[th + 2]) -
			       s.offset[th + 3].y);
	}
	return legs + s.offset[kAbdomen].y + s.offset[kChest].y + s.offset[kHead].y + s.tip[kHead].y;
}

Body syntheticBody(uint64_t seed)
{
	std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ull + 0x5851f42d4c957f2dull);
	std::uniform_real_distribution<double> uni(0.0, 1.0);
	auto in = [&](double lo, double hi) { return lo + (hi - lo) * uni(rng); };
	const double stature = in(1.40, 2.00);
	const double blend = uni(rng);
	Proportions p;
	p.stature = stature;
	p.body = BodyModel::CmuMean;
	const Skeleton cmu = makeSkeleton(p);
	p.body = BodyModel::Published;
	const Skeleton pub = makeSkeleton(p);
	Skeleton s = cmu;
	for (int i = 0; i < kSegmentCount; ++i) {
		s.offset[i] = cmu.offset[i] * (1.0 - blend) + pub.offset[i] * blend;
		s.tip[i] = cmu.tip[i] * (1.0 - blend) + pub.tip[i] * blend;
	}
	// One factor per segment length, 0.90 - 1.10; the sides differ by up
	// to 1 %.
	auto factor = [&] { return in(0.90, 1.10); };
	auto side = [&] { return in(0.995, 1.005); };
	s.offset[kChest] *= factor();
	s.offset[kHead] *= factor();
	s.offset[kLClavicle] = s.offset[kRClavicle] = s.offset[kHead];
	s.tip[kHead] *= factor();
	{
		const double w = factor(), hgt = factor();
		for (int u : {kLUpperArm, kRUpperArm}) {
			s.offset[u].x *= w;
			s.offset[u].y *= hgt;
		}
	}
	const double upper = factor(), fore = factor(), hand = factor();
	const double hipW = factor(), hipD = factor(), thigh = factor(), shin = factor(), foot = factor(),
		     toes = factor();
	for (int sd = 0; sd < 2; ++sd) {
		const int ua = kLUpperArm + 4 * sd, th = kLThigh + 4 * sd;
		s.offset[ua + 1] *= upper * side();
		s.offset[ua + 2] *= fore * side();
		s.tip[ua + 2] *= hand * side();
		s.offset[th].x *= hipW;
		s.offset[th].y *= hipD;
		s.offset[th].z *= hipD;
		s.offset[th + 1] *= thigh * side();
		s.offset[th + 2] *= shin * side();
		s.offset[th + 3] *= foot;
		s.tip[th + 3] *= toes;
	}
	chainTips(s);
	scaleSkeleton(s, stature / standingStature(s));
	Body b;
	b.name = "synthetic:" + std::to_string(seed);
	b.skeleton = s;
	b.stature = standingStature(s);
	return b;
}

Body bvhBody(const std::string &path, const io::JointMap &map, const std::string &name)
{
	io::JointMap restOnly = map;
	restOnly.dropFirstFrames = 0;
	io::MappedClip clip(io::loadBvh(path), restOnly, path);
	Body b;
	b.name = name.empty() ? path : name;
	b.skeleton = clip.skeleton();
	b.stature = standingStature(b.skeleton);
	if (!(b.stature > 0.5) || !(b.stature < 3.0))
		throw io::InputError(path + ": not a standing body: the head's tip is " + std::to_string(b.stature) +
				     " m above the toes in the rest pose (at the joint map's scale)");
	return b;
}

Body bodyFromSpec(const std::string &spec, const io::JointMap &map, const std::string &dataDir)
{
	auto after = [&](const std::string &prefix) -> std::optional<std::string> {
		if (spec.compare(0, prefix.size(), prefix) == 0)
			return spec.substr(prefix.size());
		return std::nullopt;
	};
	if (auto seed = after("synthetic:")) {
		char *end = nullptr;
		errno = 0;
		unsigned long long v = std::strtoull(seed->c_str(), &end, 10);
		if (seed->empty() || *end != '\0' || errno == ERANGE || (*seed)[0] == '-')
			throw io::InputError("--body: '" + spec + "': the seed is not a whole number");
		return syntheticBody(v);
	}
	if (auto subject = after("cmu:")) {
		if (subject->empty() || subject->find('/') != std::string::npos || subject->find("..") != std::string::npos)
			throw io::InputError("--body: '" + spec + "': expected cmu:SUBJECT (e.g. cmu:02_06)");
		return bvhBody(dataDir + "/skeletons/cmu/" + *subject + ".bvh", map, spec);
	}
	if (auto clip = after("cmu-clip:")) {
		if (clip->empty() || clip->find('/') != std::string::npos || clip->find("..") != std::string::npos)
			throw io::InputError("--body: '" + spec + "': expected cmu-clip:CLIP (e.g. cmu-clip:16_47)");
		return bvhBody(dataDir + "/motions/cmu/" + *clip + ".bvh", map, spec);
	}
	if (spec.size() > 4 && spec.compare(spec.size() - 4, 4, ".bvh") == 0)
		return bvhBody(spec, map);
	throw io::InputError("--body: '" + spec + "': expected synthetic:SEED, cmu:SUBJECT, cmu-clip:CLIP or a .bvh file");
}

std::vector<std::string> BodySplit::heldOutSynthetic(int count) const
{
	std::vector<std::string> out;
	for (uint64_t s = heldOutSeedFirst; s <= heldOutSeedLast && static_cast<int>(out.size()) < count; ++s)
		out.push_back("synthetic:" + std::to_string(s));
	return out;
}

std::vector<std::string> BodySplit::tuningSynthetic(int count) const
{
	std::vector<std::string> out;
	for (uint64_t s = tuningSeedFirst; s <= tuningSeedLast && static_cast<int>(out.size()) < count; ++s)
		out.push_back("synthetic:" + std::to_string(s));
	return out;
}

BodySplit parseBodySplit(const std::string &text, const std::string &source)
{
	using io::json_util::fail;
	nlohmann::json j = io::json_util::parse(text, source);
	if (!j.is_object())
		fail(source, "(top level)", "expected an object");
	if (!j.contains("format") || j["format"] != "doppel-body-split")
		fail(source, "format", "expected \"doppel-body-split\"");
	if (!j.contains("version") || j["version"] != 1)
		fail(source, "version", "expected 1");
	BodySplit split;
	std::set<std::string> seen;
	for (const char *half : {"tuning", "held_out"}) {
		if (!j.contains(half) || !j[half].is_object())
			fail(source, half, "expected an object");
		const nlohmann::json &h = j[half];
		auto &list = std::string(half) == "tuning" ? split.tuning : split.heldOut;
		if (!h.contains("bodies") || !h["bodies"].is_array())
			fail(source, std::string(half) + ".bodies", "expected an array of body specs");
		for (const auto &b : h["bodies"]) {
			if (!b.is_string() || b.get<std::string>().empty())
				fail(source, std::string(half) + ".bodies", "expected non-empty strings");
			if (!seen.insert(b.get<std::string>()).second)
				fail(source, std::string(half) + ".bodies",
				     "'" + b.get<std::string>() + "' is listed twice (or in both halves)");
			list.push_back(b.get<std::string>());
		}
		const std::string f = std::string(half) + ".synthetic_seeds";
		if (!h.contains("synthetic_seeds") || !h["synthetic_seeds"].is_array() || h["synthetic_seeds"].size() != 2 ||
		    !h["synthetic_seeds"][0].is_number_unsigned() || !h["synthetic_seeds"][1].is_number_unsigned())
			fail(source, f, "expected [first, last] (whole numbers)");
		uint64_t a = h["synthetic_seeds"][0].get<uint64_t>(), b = h["synthetic_seeds"][1].get<uint64_t>();
		if (a > b)
			fail(source, f, "first is after last");
		(std::string(half) == "tuning" ? split.tuningSeedFirst : split.heldOutSeedFirst) = a;
		(std::string(half) == "tuning" ? split.tuningSeedLast : split.heldOutSeedLast) = b;
	}
	if (!(split.tuningSeedLast < split.heldOutSeedFirst || split.heldOutSeedLast < split.tuningSeedFirst))
		fail(source, "held_out.synthetic_seeds", "overlaps tuning.synthetic_seeds");
	return split;
}

BodySplit loadBodySplit(const std::string &path) { return parseBodySplit(io::json_util::readFile(path), path); }

} // namespace doppel::fake
