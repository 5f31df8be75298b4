#include "io/marker_set_file.hpp"

#include "doppel/markerset_check.h"

#include <set>

#include "io/json_util.hpp"
#include "model/human_model.hpp"

namespace doppel::io {

using namespace json_util;
using solve::Cluster;
using solve::MarkerDef;
using solve::MarkerSet;

namespace {

int segmentField(const json &v, const std::string &source, const std::string &field)
{
	std::string name = string(v, source, field);
	auto s = model::segmentFromName(name);
	if (!s)
		fail(source, field, "'" + name + "' is not a human-model segment");
	return *s;
}

} // namespace

MarkerSet parseMarkerSet(const std::string &text, const std::string &source)
{
	json j = parse(text, source);
	if (string(member(j, "format", source, ""), source, "format") != "doppel-markerset")
		fail(source, "format", "expected \"doppel-markerset\"");
	if (number(member(j, "version", source, ""), source, "version", 0, 1e9) != 1)
		fail(source, "version", "only version 1 is supported");
	MarkerSet ms;
	ms.name = string(member(j, "name", source, ""), source, "name");
	if (ms.name.empty() || ms.name.size() > DOPPEL_MARKERSET_LABEL_MAX)
		fail(source, "name", "expected a string of 1.." + std::to_string(DOPPEL_MARKERSET_LABEL_MAX) +
					     " characters");
	ms.markerDiameter = number(member(j, "marker_diameter_m", source, ""), source, "marker_diameter_m",
				   DOPPEL_MARKERSET_MIN_DIAMETER_M, DOPPEL_MARKERSET_MAX_DIAMETER_M);
	if (const json *hs = optionalMember(j, "human_segments")) {
		if (!hs->is_array() || hs->size() != model::kSegmentCount)
			fail(source, "human_segments", "expected the 20 human-model segment names");
		for (int i = 0; i < model::kSegmentCount; ++i)
			if (!(*hs)[i].is_string() || (*hs)[i].get<std::string>() != model::segmentName(i))
				fail(source, "human_segments[" + std::to_string(i) + "]",
				     "expected \"" + std::string(model::segmentName(i)) + "\"");
	}
	const json &cls = member(j, "clusters", source, "");
	if (!cls.is_array())
		fail(source, "clusters", "expected an array");
	if (cls.size() > DOPPEL_MARKERSET_MAX_CLUSTERS)
		fail(source, "clusters", "more than " + std::to_string(DOPPEL_MARKERSET_MAX_CLUSTERS) + " clusters");
	for (size_t i = 0; i < cls.size(); ++i) {
		std::string f = "clusters[" + std::to_string(i) + "]";
		Cluster c;
		c.name = string(member(cls[i], "segment", source, f), source, f + ".segment");
		if (ms.findCluster(c.name))
			fail(source, f + ".segment", "duplicate cluster '" + c.name + "'");
		c.segment = segmentField(member(cls[i], "human_segment", source, f), source, f + ".human_segment");
		for (const Cluster &o : ms.clusters)
			if (o.segment == c.segment)
				fail(source, f + ".human_segment", "segment already has a cluster");
		c.originInSegment = vec3(member(cls[i], "nominal_origin_in_segment", source, f), source,
					 f + ".nominal_origin_in_segment", 2.0);
		if (const json *r = optionalMember(cls[i], "placement_range_m"))
			c.placementRange = number(*r, source, f + ".placement_range_m", 0.0, 0.3);
		if (const json *v = optionalMember(cls[i], "above_vertex_m")) {
			c.aboveVertex = number(*v, source, f + ".above_vertex_m", 0.0, 0.1);
			if (c.segment != model::kHead)
				fail(source, f + ".above_vertex_m", "only a head cluster sits on the vertex");
		}
		ms.clusters.push_back(c);
	}
	const json &mks = member(j, "markers", source, "");
	if (!mks.is_array())
		fail(source, "markers", "expected an array");
	if (mks.empty() || mks.size() > DOPPEL_MARKERSET_MAX_MARKERS)
		fail(source, "markers", "expected 1.." + std::to_string(DOPPEL_MARKERSET_MAX_MARKERS) + " markers");
	std::set<int> ids;
	for (size_t i = 0; i < mks.size(); ++i) {
		std::string f = "markers[" + std::to_string(i) + "]";
		const json &e = mks[i];
		MarkerDef m;
		m.label = string(member(e, "label", source, f), source, f + ".label");
		if (m.label.empty() || m.label.size() > DOPPEL_MARKERSET_LABEL_MAX)
			fail(source, f + ".label", "expected a string of 1.." + std::to_string(DOPPEL_MARKERSET_LABEL_MAX) +
							   " characters");
		if (ms.findLabel(m.label))
			fail(source, f + ".label", "duplicate label '" + m.label + "'");
		m.wireId = static_cast<int>(number(member(e, "wire_id", source, f), source, f + ".wire_id", 0, 254));
		if (!member(e, "wire_id", source, f).is_number_integer())
			fail(source, f + ".wire_id", "expected an integer");
		if (!ids.insert(m.wireId).second)
			fail(source, f + ".wire_id", "duplicate wire id " + std::to_string(m.wireId));
		if (const json *cl = optionalMember(e, "cluster")) {
			std::string cn = string(*cl, source, f + ".cluster");
			auto ci = ms.findCluster(cn);
			if (!ci)
				fail(source, f + ".cluster", "unknown cluster '" + cn + "'");
			m.cluster = *ci;
			m.inCluster = vec3(member(e, "p", source, f), source, f + ".p", DOPPEL_MARKERSET_MAX_COORDINATE_M);
			m.segment = ms.clusters[*ci].segment;
			m.offsetInSegment = ms.clusters[*ci].originInSegment + m.inCluster;
			ms.clusters[*ci].markers.push_back(static_cast<int>(ms.markers.size()));
			if (optionalMember(e, "placement_range_m"))
				fail(source, f + ".placement_range_m",
				     "a cluster marker moves with its cluster's placement_range_m");
		} else {
			m.segment = segmentField(member(e, "human_segment", source, f), source, f + ".human_segment");
			m.offsetInSegment = vec3(member(e, "nominal_offset_in_segment", source, f), source,
						 f + ".nominal_offset_in_segment", 2.0);
			if (const json *r = optionalMember(e, "placement_range_m"))
				m.placementRange = number(*r, source, f + ".placement_range_m", 0.0, 0.3);
		}
		ms.markers.push_back(m);
	}
	// A cluster's own "markers" list, when given, must name exactly its markers.
	for (size_t i = 0; i < cls.size(); ++i) {
		const json *names = optionalMember(cls[i], "markers");
		if (!names)
			continue;
		std::string f = "clusters[" + std::to_string(i) + "].markers";
		if (!names->is_array())
			fail(source, f, "expected an array of marker labels");
		std::set<std::string> listed, actual;
		for (const json &n : *names)
			listed.insert(string(n, source, f));
		for (int mi : ms.clusters[i].markers)
			actual.insert(ms.markers[mi].label);
		if (listed != actual)
			fail(source, f, "does not match the markers whose \"cluster\" is '" + ms.clusters[i].name + "'");
	}
	// The cluster geometry rules shared with the box (common/).
	for (size_t i = 0; i < ms.clusters.size(); ++i) {
		const Cluster &c = ms.clusters[i];
		const std::string f = "clusters[" + std::to_string(i) + "]";
		if (c.markers.size() > DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS)
			fail(source, f + ".markers", "cluster \"" + c.name + "\": more than " +
							     std::to_string(DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS) + " markers");
		double p[DOPPEL_MARKERSET_MAX_CLUSTER_MARKERS][3];
		for (size_t k = 0; k < c.markers.size(); ++k)
			for (int a = 0; a < 3; ++a)
				p[k][a] = ms.markers[c.markers[k]].inCluster[a];
		double sides[3];
		const json *sl = optionalMember(cls[i], "side_lengths_m");
		if (sl) {
			const char *names[3] = {"ab", "bc", "ca"};
			for (int k = 0; k < 3; ++k)
				sides[k] = number(member(*sl, names[k], source, f + ".side_lengths_m"), source,
						  f + ".side_lengths_m." + names[k], 0.0, 10.0);
		}
		const char *field = "markers";
		char why[200];
		if (doppel_cluster_check(p, static_cast<int>(c.markers.size()), sl ? sides : nullptr, &field, why,
					 sizeof why))
			fail(source, f + "." + field, "cluster \"" + c.name + "\": " + why);
	}
	return ms;
}

MarkerSet loadMarkerSet(const std::string &path) { return parseMarkerSet(readFile(path), path); }

} // namespace doppel::io
