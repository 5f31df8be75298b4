#include "io/calibration_report_file.hpp"

#include <nlohmann/json.hpp>

namespace doppel::io {

namespace {

using nlohmann::json;
using solve::Estimate;
using solve::PointEstimate;

double round6(double v) { return std::round(v * 1e6) / 1e6; }

json estimateJson(const Estimate &e)
{
	return {{"value", round6(e.value)}, {"sigma", round6(e.sigma)}, {"source", solve::sourceName(e.source)}};
}

json pointJson(const PointEstimate &p)
{
	return {{"value", {round6(p.value.x), round6(p.value.y), round6(p.value.z)}},
		{"sigma", {round6(p.sigma.x), round6(p.sigma.y), round6(p.sigma.z)}},
		{"source", solve::sourceName(p.source)}};
}

const char *rangeUnit(solve::RoutineStep s)
{
	switch (s) {
	case solve::RoutineStep::StandStill:
		return "s";
	case solve::RoutineStep::Squat:
		return "m";
	default:
		return "deg";
	}
}

} // namespace

std::string calibrationReportJson(const solve::CalibrationReport &r)
{
	json j;
	j["format"] = "doppel-calibration-report";
	j["version"] = 1;
	j["frames"] = r.framesUsed;
	j["quick_start"] = r.quickStart;
	j["summary"] = r.summary();
	j["stature"] = estimateJson(r.statureEstimate);
	json bones;
	const char *sides[2] = {"left", "right"};
	for (int s = 0; s < 2; ++s) {
		const std::string p = sides[s];
		bones[p + "_upper_arm"] = estimateJson(r.upperArm[s]);
		bones[p + "_forearm"] = estimateJson(r.forearm[s]);
		bones[p + "_thigh"] = estimateJson(r.thigh[s]);
		bones[p + "_shin"] = estimateJson(r.shin[s]);
	}
	j["bones"] = bones;
	json jc;
	jc["neck_in_head"] = pointJson(r.neckInHead);
	jc["neck_in_chest"] = pointJson(r.neckInChest);
	jc["lumbar_in_chest"] = pointJson(r.lumbarInChest);
	jc["lumbar_in_pelvis"] = pointJson(r.lumbarInPelvis);
	for (int s = 0; s < 2; ++s) {
		jc[std::string(sides[s]) + "_shoulder"] = pointJson(r.shoulder[s]);
		jc[std::string(sides[s]) + "_hip"] = pointJson(r.hip[s]);
	}
	j["joint_centres"] = jc;
	json clusters = json::object(), markers = json::object();
	for (size_t i = 0; i < r.clusterNames.size() && i < r.clusterOrigin.size(); ++i)
		clusters[r.clusterNames[i]] = pointJson(r.clusterOrigin[i]);
	for (size_t i = 0; i < r.markerLabels.size() && i < r.markerOffset.size(); ++i)
		markers[r.markerLabels[i]] = pointJson(r.markerOffset[i]);
	j["marker_offsets"] = {{"clusters", clusters}, {"markers", markers}};
	json steps = json::array();
	for (const solve::StepReport &s : r.steps)
		steps.push_back({{"name", std::string(solve::routineStep(s.step).name)},
				 {"seen", s.seen},
				 {"complete", s.complete},
				 {"used", s.used},
				 {"seconds", round6(s.seconds)},
				 {"range", round6(s.range)},
				 {"range_unit", rangeUnit(s.step)},
				 {"note", s.note}});
	j["steps"] = steps;
	j["missed"] = r.missed();
	return j.dump(2) + "\n";
}

} // namespace doppel::io
