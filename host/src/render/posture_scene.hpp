// render/posture_scene.hpp - characters from recorded postures (posture
// JSONL of doppel-solve and doppel-fake --truth), and a standing opponent,
// for tools that draw recordings. Pure.
#pragma once

#include "io/posture_jsonl.hpp"
#include "render/frame.hpp"

namespace doppel::render {

// A skeleton whose segment offsets reproduce the record's origins in the
// parent frames its posture gives. The file has no leaf ends (top of the
// head, finger and toe tips): those come from the mean body shape scaled to
// the recorded leg and spine lengths.
model::Skeleton skeletonFromRecord(const io::PostureRecord &r);

// The recorded character: skeletonFromRecord() posed by the record, with
// no colour of its own (the renderer's default for its role).
Character characterFromRecord(const io::PostureRecord &r);

// A standing opponent in a guard stance (arms down, forearms forward) of the
// given stature, its pelvis above floor point (x, z), facing heading (yaw
// about +Y, 0 = facing +Z); no colour of its own.
Character guardOpponent(double stature, double x, double z, double heading);

} // namespace doppel::render
