// io/calibration_report_file.hpp - the measured player as JSON
// (doppel-solve --calibration-report FILE.json), for the HUD and for
// evaluations: format "doppel-calibration-report" version 1.
//
//   stature, bones.{left,right}_{upper_arm,forearm,thigh,shin}:
//       {"value": metres, "sigma": metres, "source": "measured"|"prior"|"combined"}
//   joint_centres.{neck_in_head, neck_in_chest, lumbar_in_chest,
//       lumbar_in_pelvis, left_shoulder, right_shoulder (chest cluster frame),
//       left_hip, right_hip (pelvis cluster frame)}:
//       {"value": [x, y, z], "sigma": [x, y, z], "source": ...} (metres, the
//       cluster's frame: the markers' centroid and axes)
//   marker_offsets.clusters.NAME (the cluster origin in its segment frame),
//   marker_offsets.markers.LABEL (a single marker in its segment frame):
//       the same form
//   steps: [{"name", "seen", "complete", "used", "seconds", "range",
//       "range_unit", "note"}] in routine order; missed: ["name: note"];
//   quick_start, frames, summary.
#pragma once

#include <string>

#include "solve/performer_calibration.hpp"

namespace doppel::io {

std::string calibrationReportJson(const solve::CalibrationReport &report);

} // namespace doppel::io
