#include "io/marker_jsonl.hpp"

#include <cmath>
#include <cstdio>
#include <istream>

#include "io/json_util.hpp"
#include "solve/frame_limits.hpp"

namespace doppel::io {

using namespace json_util;
using solve::MarkerFrame;
using solve::MarkerSet;

// Ranges the reader accepts and the writer keeps to: the shared ones.
using solve::kMaxCoordinate;
using solve::kMaxResidualMm;
constexpr double kMaxTime = solve::kMaxFrameTime;

solve::MarkerFrame parseMarkerLine(const std::string &line, const MarkerSet &set,
				   const std::string &where)
{
	json j = parseObjectLine(line, where);
	MarkerFrame f;
	const json &fr = member(j, "frame", where, "");
	if (!fr.is_number_integer())
		fail(where, "frame", "expected an integer");
	f.frame = static_cast<int64_t>(number(fr, where, "frame", 0, 9.0e15));
	f.t = number(member(j, "t", where, ""), where, "t", -kMaxTime, kMaxTime);
	const json &mk = member(j, "markers", where, "");
	if (!mk.is_array())
		fail(where, "markers", "expected an array");
	if (mk.size() > 64)
		fail(where, "markers", "more than 64 markers");
	for (size_t i = 0; i < mk.size(); ++i) {
		std::string fld = "markers[" + std::to_string(i) + "]";
		const json &e = mk[i];
		solve::ObservedMarker m;
		m.trackId = static_cast<int>(number(member(e, "id", where, fld), where, fld + ".id", 0, 65535));
		const json &lab = member(e, "label", where, fld);
		if (!lab.is_null()) {
			std::string l = string(lab, where, fld + ".label");
			auto idx = set.findLabel(l);
			if (!idx)
				fail(where, fld + ".label", "'" + l + "' is not in marker set " + set.name);
			m.marker = *idx;
		}
		m.position = vec3(member(e, "p", where, fld), where, fld + ".p", kMaxCoordinate);
		if (const json *c = optionalMember(e, "cams"))
			m.cameras = static_cast<int>(number(*c, where, fld + ".cams", 0, 255));
		if (const json *r = optionalMember(e, "res_mm"))
			m.residualMm = number(*r, where, fld + ".res_mm", 0, kMaxResidualMm);
		f.markers.push_back(m);
	}
	if (const json *sg = optionalMember(j, "segments")) {
		if (!sg->is_array())
			fail(where, "segments", "expected an array");
		if (sg->size() > 16)
			fail(where, "segments", "more than 16 segments");
		for (size_t i = 0; i < sg->size(); ++i) {
			std::string fld = "segments[" + std::to_string(i) + "]";
			const json &e = (*sg)[i];
			solve::ObservedSegment s;
			std::string l = string(member(e, "label", where, fld), where, fld + ".label");
			auto ci = set.findCluster(l);
			if (!ci)
				fail(where, fld + ".label", "'" + l + "' is not a cluster of marker set " + set.name);
			s.cluster = *ci;
			s.position = vec3(member(e, "p", where, fld), where, fld + ".p", kMaxCoordinate);
			const json &q = member(e, "q", where, fld);
			if (!q.is_array() || q.size() != 4)
				fail(where, fld + ".q", "expected [x, y, z, w]");
			double v[4];
			for (int k = 0; k < 4; ++k)
				v[k] = number(q[k], where, fld + ".q[" + std::to_string(k) + "]", -1.001, 1.001);
			double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
			if (std::abs(n - 1.0) > 1e-3)
				fail(where, fld + ".q", "not a unit quaternion (norm " + std::to_string(n) + ")");
			s.rotation = glm::normalize(model::Quat(v[3], v[0], v[1], v[2]));
			if (const json *er = optionalMember(e, "err_mm"))
				s.errorMm = number(*er, where, fld + ".err_mm", 0, kMaxResidualMm);
			f.segments.push_back(s);
		}
	}
	int dup = solve::duplicateLabel(f);
	if (dup >= 0)
		fail(where, "markers", "label '" + set.markers[dup].label + "' used by two markers");
	return f;
}

namespace {

// What the writer refuses, so that it never writes a line the reader (or
// any JSON parser: nan, inf) would reject: the reader's own ranges.
void checkWritable(const MarkerFrame &f, const MarkerSet &set)
{
	auto bad = [&](const std::string &field, double v) {
		throw InputError("marker frame " + std::to_string(f.frame) + ": " + field + ": value " +
				 shortNumber(v) + " not writable (not finite or out of range)");
	};
	auto within = solve::withinRange;
	if (!within(f.t, -kMaxTime, kMaxTime))
		bad("t", f.t);
	for (const auto &m : f.markers) {
		const std::string at = m.marker >= 0 ? set.markers[m.marker].label : "unlabelled " + std::to_string(m.trackId);
		for (int k = 0; k < 3; ++k)
			if (!within(m.position[k], -kMaxCoordinate, kMaxCoordinate))
				bad("marker " + at + ".p", m.position[k]);
		if (!within(m.residualMm, 0.0, kMaxResidualMm))
			bad("marker " + at + ".res_mm", m.residualMm);
	}
	for (const auto &sg : f.segments) {
		const std::string at = "segment " + set.clusters[sg.cluster].name;
		for (int k = 0; k < 3; ++k)
			if (!within(sg.position[k], -kMaxCoordinate, kMaxCoordinate))
				bad(at + ".p", sg.position[k]);
		for (int k = 0; k < 4; ++k)
			if (!within(sg.rotation[k], -1.0 - 1e-9, 1.0 + 1e-9))
				bad(at + ".q", sg.rotation[k]);
		if (!within(sg.errorMm, 0.0, kMaxResidualMm))
			bad(at + ".err_mm", sg.errorMm);
	}
}

} // namespace

std::string formatMarkerLine(const MarkerFrame &f, const MarkerSet &set)
{
	checkWritable(f, set);
	std::string out;
	out.reserve(1500);
	char buf[256];
	std::snprintf(buf, sizeof buf, "{\"frame\":%lld,\"t\":%.6f,\"markers\":[",
		      static_cast<long long>(f.frame), f.t);
	out += buf;
	for (size_t i = 0; i < f.markers.size(); ++i) {
		const auto &m = f.markers[i];
		if (i)
			out += ',';
		std::snprintf(buf, sizeof buf, "{\"id\":%d,\"label\":", m.trackId);
		out += buf;
		if (m.marker >= 0)
			out += "\"" + set.markers[m.marker].label + "\"";
		else
			out += "null";
		std::snprintf(buf, sizeof buf, ",\"p\":[%.6f,%.6f,%.6f],\"cams\":%d,\"res_mm\":%.3f}",
			      m.position.x, m.position.y, m.position.z, m.cameras, m.residualMm);
		out += buf;
	}
	out += "],\"segments\":[";
	for (size_t i = 0; i < f.segments.size(); ++i) {
		const auto &s = f.segments[i];
		if (i)
			out += ',';
		std::snprintf(buf, sizeof buf,
			      "{\"label\":\"%s\",\"p\":[%.6f,%.6f,%.6f],\"q\":[%.7f,%.7f,%.7f,%.7f],\"err_mm\":%.3f}",
			      set.clusters[s.cluster].name.c_str(), s.position.x, s.position.y, s.position.z,
			      s.rotation.x, s.rotation.y, s.rotation.z, s.rotation.w, s.errorMm);
		out += buf;
	}
	out += "]}";
	return out;
}

std::vector<MarkerFrame> readMarkerJsonl(std::istream &in, const MarkerSet &set, const std::string &source)
{
	std::vector<MarkerFrame> frames;
	forEachLine(in, source, [&](const std::string &line, const std::string &where) {
		MarkerFrame f = parseMarkerLine(line, set, where);
		if (!frames.empty())
			checkFollows(f.frame, f.t, frames.back().frame, frames.back().t, where);
		frames.push_back(std::move(f));
	});
	return frames;
}

} // namespace doppel::io
