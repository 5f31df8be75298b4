// control/library_files.cpp - clips, sidecars, index and hits from files.
#include "control/library_files.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <optional>
#include <fstream>
#include <sstream>

#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"
#include "io/json_util.hpp"

namespace doppel::control {

namespace ju = io::json_util;
using io::InputError;
using nlohmann::json;

namespace {

MotionClip fromMapped(const io::MappedClip &m, const std::string &path)
{
	MotionClip c;
	const size_t slash = path.find_last_of('/');
	c.name = path.substr(slash == std::string::npos ? 0 : slash + 1);
	if (c.name.size() > 4 && c.name.compare(c.name.size() - 4, 4, ".bvh") == 0)
		c.name.resize(c.name.size() - 4);
	c.frameTime = m.frameTime();
	c.skeleton = m.skeleton();
	if (!(c.frameTime > 1e-4 && c.frameTime < 1.0))
		throw InputError(path + ": Frame Time: " + ju::shortNumber(c.frameTime) + " s is not in [0.0001, 1]");
	c.frames.reserve(static_cast<size_t>(m.frameCount()));
	for (int i = 0; i < m.frameCount(); ++i)
		c.frames.push_back(m.posture(i));
	if (c.frames.size() < 3)
		throw InputError(path + ": Frames: fewer than 3 frames");
	return c;
}

std::string dirOf(const std::string &path)
{
	const size_t slash = path.find_last_of('/');
	return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

std::string sidecarOf(const std::string &bvh)
{
	if (bvh.size() > 4 && bvh.compare(bvh.size() - 4, 4, ".bvh") == 0)
		return bvh.substr(0, bvh.size() - 4) + ".json";
	return bvh + ".json";
}

void readKeytimes(const json &k, const std::string &src, const std::string &field, Keytimes &kt, double dur)
{
	if (!k.is_object())
		ju::fail(src, field, "expected an object");
	const std::pair<const char *, double *> names[] = {{"impact", &kt.impact}, {"key", &kt.key},
							    {"phase2", &kt.phase2}, {"phase3", &kt.phase3},
							    {"end", &kt.end}};
	for (auto [name, dst] : names)
		if (const json *v = ju::optionalMember(k, name))
			// Written to 9 digits: allow their rounding past the end.
			*dst = std::min(dur, ju::number(*v, src, field + "." + name, 0.0, dur + 1e-6 * (1.0 + dur)));
}

} // namespace

MotionClip loadMappedClip(const std::string &bvhPath, const std::string &jointMapPath)
{
	io::JointMap map = io::loadJointMap(jointMapPath);
	return fromMapped(io::MappedClip(io::loadBvh(bvhPath), map, bvhPath), bvhPath);
}

MotionClip loadModelClip(const std::string &bvhPath)
{
	io::JointMap map;
	map.name = "doppel";
	map.scale = 1.0;
	map.dropFirstFrames = 0;
	for (int s = 0; s < model::kSegmentCount; ++s) {
		map.origin[static_cast<size_t>(s)] = std::string(model::segmentName(s));
		map.frame[static_cast<size_t>(s)] = map.origin[static_cast<size_t>(s)];
	}
	for (int leaf : {model::kHead, model::kLHand, model::kRHand, model::kLToe, model::kRToe})
		map.tipEndOf[static_cast<size_t>(leaf)] = map.origin[static_cast<size_t>(leaf)];
	return fromMapped(io::MappedClip(io::loadBvh(bvhPath), map, bvhPath), bvhPath);
}

ReactionClip loadReactionClip(const std::string &bvhPath)
{
	ReactionClip rc;
	rc.motion = loadModelClip(bvhPath);
	const std::string side = sidecarOf(bvhPath);
	io::openInputFile(side); // the one-line "cannot open" error
	const json j = ju::parse(ju::readFile(side), side);
	if (!j.is_object())
		ju::fail(side, "JSON", "expected an object");
	if (ju::string(ju::member(j, "format", side, ""), side, "format") != "doppel-reaction")
		ju::fail(side, "format", "expected \"doppel-reaction\"");
	if (ju::number(ju::member(j, "version", side, ""), side, "version", 1, 1) != 1)
		ju::fail(side, "version", "expected 1");
	const json &imp = ju::member(j, "impact", side, "");
	const double dur = rc.motion.duration();
	const double t = ju::number(ju::member(imp, "t", side, "impact"), side, "impact.t", 0.0, dur);
	const std::string seg = ju::string(ju::member(imp, "segment", side, "impact"), side, "impact.segment");
	if (!model::segmentFromName(seg))
		ju::fail(side, "impact.segment", "'" + seg + "' is not a segment name");
	ju::vec3(ju::member(imp, "direction", side, "impact"), side, "impact.direction", 1e3);
	ju::number(ju::member(imp, "impulse", side, "impact"), side, "impact.impulse", 0.0, 1e4);
	const std::string out = ju::string(ju::member(j, "outcome", side, ""), side, "outcome");
	auto o = outcomeFromName(out);
	if (!o)
		ju::fail(side, "outcome", "'" + out + "' is not recover, step or fall");
	rc.outcome = *o;
	try {
		analyzeReaction(rc, t);
	} catch (const std::invalid_argument &e) {
		throw InputError(bvhPath + ": " + e.what());
	}
	if (const json *k = ju::optionalMember(j, "keytimes")) {
		if (!k->is_object())
			ju::fail(side, "keytimes", "expected an object");
		// The generator's names (data/motions/reactions/README.md):
		// step -> phase 2 begins; settled -> recovered (phase 3 of a
		// recovery); ground -> the passive phase has begun by then.
		auto opt = [&](const char *name) -> std::optional<double> {
			const json *v = ju::optionalMember(*k, name);
			if (!v || v->is_null())
				return std::nullopt;
			return ju::number(*v, side, std::string("keytimes.") + name, 0.0, dur + 1e-6);
		};
		Keytimes &kt = rc.keytimes;
		if (auto st = opt("step"))
			kt.phase2 = std::clamp(*st, kt.key, kt.end);
		if (rc.outcome == Outcome::kFall) {
			if (auto g = opt("ground"))
				kt.phase3 = std::min(kt.phase3, *g);
		} else if (auto se = opt("settled")) {
			kt.phase3 = *se;
		}
		kt.phase3 = std::clamp(kt.phase3, kt.phase2, kt.end);
		readKeytimes(*k, side, "keytimes", kt, dur);
	}
	return rc;
}

void writeReactionIndex(const std::string &indexPath, const std::vector<std::string> &files,
			const std::vector<ReactionClip> &clips)
{
	std::ostringstream o;
	o.precision(9);
	o << "{\"format\": \"doppel-reaction-db\", \"version\": 1,\n"
	     " \"key_layout\": \"xcom-ankles (x z), xee-lwrist-lshoulder, xee-rwrist-rshoulder, xee-lankle-lhip, "
	     "xee-rankle-rhip, xee-headtop-pelvis; heading frame x left y up z front; metres\",\n"
	     " \"clips\": [";
	for (size_t i = 0; i < clips.size(); ++i) {
		const Keytimes &k = clips[i].keytimes;
		o << (i ? ",\n  " : "\n  ") << "{\"file\": " << json(files[i]).dump()
		  << ", \"outcome\": \"" << outcomeName(clips[i].outcome) << "\", \"keytimes\": {\"impact\": " << k.impact
		  << ", \"key\": " << k.key << ", \"phase2\": " << k.phase2 << ", \"phase3\": " << k.phase3
		  << ", \"end\": " << k.end << "}, \"key\": [";
		for (size_t d = 0; d < kKeySize; ++d)
			o << (d ? ", " : "") << clips[i].key[d];
		o << "]}";
	}
	o << "\n ]}\n";
	writeFileAtomic(indexPath, o.str());
}

void loadReactionIndex(const std::string &indexPath, MotionLibrary &lib)
{
	io::openInputFile(indexPath);
	const json j = ju::parse(ju::readFile(indexPath), indexPath);
	const std::string &src = indexPath;
	if (!j.is_object() || ju::string(ju::member(j, "format", src, ""), src, "format") != "doppel-reaction-db")
		ju::fail(src, "format", "expected \"doppel-reaction-db\"");
	if (ju::number(ju::member(j, "version", src, ""), src, "version", 1, 1) != 1)
		ju::fail(src, "version", "expected 1");
	const json &clips = ju::member(j, "clips", src, "");
	if (!clips.is_array())
		ju::fail(src, "clips", "expected an array");
	if (clips.size() > 100000)
		ju::fail(src, "clips", "more than 100000 clips");
	const std::string dir = dirOf(indexPath);
	for (size_t i = 0; i < clips.size(); ++i) {
		const std::string f = "clips[" + std::to_string(i) + "]";
		const json &c = clips[i];
		if (!c.is_object())
			ju::fail(src, f, "expected an object");
		const std::string file = ju::string(ju::member(c, "file", src, f), src, f + ".file");
		ReactionClip rc;
		rc.motion = loadModelClip(file.size() && file[0] == '/' ? file : dir + "/" + file);
		const std::string out = ju::string(ju::member(c, "outcome", src, f), src, f + ".outcome");
		auto o = outcomeFromName(out);
		if (!o)
			ju::fail(src, f + ".outcome", "'" + out + "' is not recover, step or fall");
		rc.outcome = *o;
		rc.keytimes.end = rc.motion.duration();
		readKeytimes(ju::member(c, "keytimes", src, f), src, f + ".keytimes", rc.keytimes,
			     rc.motion.duration());
		const json &key = ju::member(c, "key", src, f);
		if (!key.is_array() || key.size() != kKeySize)
			ju::fail(src, f + ".key", "expected " + std::to_string(kKeySize) + " numbers");
		for (size_t d = 0; d < kKeySize; ++d)
			rc.key[d] = static_cast<float>(ju::number(key[d], src, f + ".key", -100.0, 100.0));
		lib.addReaction(std::move(rc));
	}
}

std::vector<Impact> loadHits(const std::string &path)
{
	std::ifstream in = io::openInputFile(path);
	std::vector<Impact> hits;
	ju::forEachLine(in, path, [&](const std::string &line, const std::string &where) {
		const json j = ju::parseObjectLine(line, where);
		for (auto it = j.begin(); it != j.end(); ++it)
			if (it.key() != "t" && it.key() != "segment" && it.key() != "direction" && it.key() != "impulse")
				ju::fail(where, it.key(), "unknown key (expected t, segment, direction, impulse)");
		Impact h;
		h.t = ju::number(ju::member(j, "t", where, ""), where, "t", 0.0, 1e6);
		const std::string seg = ju::string(ju::member(j, "segment", where, ""), where, "segment");
		auto s = model::segmentFromName(seg);
		if (!s)
			ju::fail(where, "segment", "'" + seg + "' is not a segment name (pelvis, abdomen, chest, head, ...)");
		h.segment = *s;
		h.direction = ju::vec3(ju::member(j, "direction", where, ""), where, "direction", 1e3);
		if (!(glm::length(h.direction) > 1e-9))
			ju::fail(where, "direction", "must not be zero");
		h.direction = glm::normalize(h.direction);
		h.impulse = ju::number(ju::member(j, "impulse", where, ""), where, "impulse", 1e-9, 1000.0);
		if (!hits.empty() && h.t < hits.back().t)
			ju::fail(where, "t", "goes back in time (hits must be in time order)");
		if (hits.size() >= 1000000)
			ju::fail(where, "JSON", "more than 1000000 hits");
		hits.push_back(h);
	});
	return hits;
}

std::unique_ptr<walk::WalkMotion> loadWalkMotion(const std::string &cmuDir, const std::string &jointMapPath,
						 const model::Skeleton &avatar)
{
	std::vector<walk::ExampleClip> clips;
	for (const std::string &name : walk::defaultExampleNames()) {
		MotionClip c = loadMappedClip(cmuDir + "/" + name + ".bvh", jointMapPath);
		clips.push_back(walk::ExampleClip{c.name, c.frameTime, c.skeleton, std::move(c.frames)});
	}
	walk::WalkMotionOptions mo;
	mo.avatar = avatar; // retargeted to the avatar's bones, hips on its hip joints
	try {
		return std::make_unique<walk::WalkMotion>(std::move(clips), mo);
	} catch (const std::invalid_argument &e) {
		throw InputError(cmuDir + ": " + e.what());
	}
}

void writeFileAtomic(const std::string &path, const std::string &text)
{
	const std::string tmp = path + ".tmp";
	std::FILE *f = std::fopen(tmp.c_str(), "wb");
	if (!f)
		throw InputError(path + ": cannot create file (" + std::strerror(errno) + ")");
	const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
	const bool closed = std::fclose(f) == 0;
	if (!ok || !closed) {
		std::remove(tmp.c_str());
		throw InputError(path + ": write error");
	}
	if (std::rename(tmp.c_str(), path.c_str()) != 0) {
		const std::string why = std::strerror(errno);
		std::remove(tmp.c_str());
		throw InputError(path + ": cannot replace file (" + why + ")");
	}
}

} // namespace doppel::control
