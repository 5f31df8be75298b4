#include "io/posture_jsonl.hpp"

#include <cmath>
#include <cstdio>
#include <istream>

#include "io/json_util.hpp"

namespace doppel::io {

using namespace json_util;
using model::kSegmentCount;

namespace {

// Ranges the reader accepts and the writer keeps to.
constexpr double kMaxTime = 1e9;       // |t|, seconds
constexpr double kMaxPosition = 1e4;   // origins and root.p, metres per axis
constexpr double kMaxRotation = 1e3;   // root.q and joints, radians per axis

// Refuses what the reader would reject (or no JSON parser reads: nan, inf),
// so a line is never written that cannot be read back.
void appendVec(std::string &out, const model::Vec3 &v, double limit, int64_t frame, const std::string &field)
{
	for (int k = 0; k < 3; ++k)
		if (!(std::isfinite(v[k]) && std::abs(v[k]) <= limit))
			throw InputError("posture frame " + std::to_string(frame) + ": " + field + ": value " +
					 shortNumber(v[k]) + " not writable (not finite or beyond " +
					 shortNumber(limit) + ")");
	char buf[96];
	std::snprintf(buf, sizeof buf, "[%.6f,%.6f,%.6f]", v.x, v.y, v.z);
	out += buf;
}

} // namespace

std::string formatPostureLine(const PostureRecord &r)
{
	if (!(std::isfinite(r.t) && std::abs(r.t) <= kMaxTime))
		throw InputError("posture frame " + std::to_string(r.frame) + ": t: value " + shortNumber(r.t) +
				 " not writable (not finite or beyond 1e9)");
	std::string out;
	out.reserve(2200);
	char buf[96];
	std::snprintf(buf, sizeof buf, "{\"frame\":%lld,\"t\":%.6f,\"origins\":{",
		      static_cast<long long>(r.frame), r.t);
	out += buf;
	for (int s = 0; s < kSegmentCount; ++s) {
		if (s)
			out += ',';
		out += '"';
		out += model::segmentName(s);
		out += "\":";
		appendVec(out, r.origins[s], kMaxPosition, r.frame, "origins." + std::string(model::segmentName(s)));
	}
	out += "},\"root\":{\"p\":";
	appendVec(out, r.posture.rootPosition, kMaxPosition, r.frame, "root.p");
	out += ",\"q\":";
	appendVec(out, r.posture.rootRotation, kMaxRotation, r.frame, "root.q");
	out += "},\"joints\":{";
	for (int s = 1; s < kSegmentCount; ++s) {
		if (s > 1)
			out += ',';
		out += '"';
		out += model::segmentName(s);
		out += "\":";
		appendVec(out, r.posture.joints[s - 1], kMaxRotation, r.frame, "joints." + std::string(model::segmentName(s)));
	}
	out += '}';
	if (r.confidence) {
		out += ",\"confidence\":{";
		for (int s = 0; s < kSegmentCount; ++s) {
			const double c = (*r.confidence)[s];
			if (!(c >= 0.0 && c <= 1.0))
				throw InputError("posture frame " + std::to_string(r.frame) + ": confidence." +
						 std::string(model::segmentName(s)) + ": value " + shortNumber(c) +
						 " not writable (not in 0..1)");
			std::snprintf(buf, sizeof buf, "%s\"%s\":%.3f", s ? "," : "",
				      std::string(model::segmentName(s)).c_str(), c);
			out += buf;
		}
		out += '}';
	}
	out += '}';
	return out;
}

PostureRecord parsePostureLine(const std::string &line, const std::string &where)
{
	json j = parseObjectLine(line, where);
	PostureRecord r;
	const json &fr = member(j, "frame", where, "");
	if (!fr.is_number_integer())
		fail(where, "frame", "expected an integer");
	r.frame = static_cast<int64_t>(number(fr, where, "frame", 0, 9.0e15));
	r.t = number(member(j, "t", where, ""), where, "t", -kMaxTime, kMaxTime);
	const json &o = member(j, "origins", where, "");
	const json &joints = member(j, "joints", where, "");
	const json &root = member(j, "root", where, "");
	r.posture.rootPosition = vec3(member(root, "p", where, "root"), where, "root.p", kMaxPosition);
	r.posture.rootRotation = vec3(member(root, "q", where, "root"), where, "root.q", kMaxRotation);
	for (int s = 0; s < kSegmentCount; ++s) {
		std::string name(model::segmentName(s));
		r.origins[s] = vec3(member(o, name.c_str(), where, "origins"), where, "origins." + name, kMaxPosition);
		if (s > 0)
			r.posture.joints[s - 1] = vec3(member(joints, name.c_str(), where, "joints"), where,
						       "joints." + name, kMaxRotation);
	}
	if (const json *c = optionalMember(j, "confidence")) {
		std::array<double, kSegmentCount> conf{};
		for (int s = 0; s < kSegmentCount; ++s) {
			std::string name(model::segmentName(s));
			conf[s] = number(member(*c, name.c_str(), where, "confidence"), where,
					 "confidence." + name, 0.0, 1.0);
		}
		r.confidence = conf;
	}
	return r;
}

std::vector<PostureRecord> readPostureJsonl(std::istream &in, const std::string &source)
{
	std::vector<PostureRecord> out;
	forEachLine(in, source, [&](const std::string &line, const std::string &where) {
		PostureRecord r = parsePostureLine(line, where);
		if (!out.empty())
			checkFollows(r.frame, r.t, out.back().frame, out.back().t, where);
		out.push_back(std::move(r));
	});
	return out;
}

} // namespace doppel::io
