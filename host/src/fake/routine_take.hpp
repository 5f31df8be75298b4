// fake/routine_take.hpp - a booth take of one body: the calibration routine
// (fake/routine_performer.hpp), optionally followed by a motion clip
// retargeted onto the body, at a fixed frame rate.
//
// Retargeting: the clip's joint rotations (io::MappedClip::posture) on the
// body's bones; the root's path scaled by the body's standing hip height
// over the clip skeleton's (so the feet stay on the floor and steps keep
// their proportion to the legs), and moved so the clip starts where the
// routine ended (its heading is the clip's own). Between the routine and
// the clip the posture is blended over kBlendSeconds (rotations slerped, the
// root interpolated); the clip's first frame is played at clipStart().
#pragma once

#include <cstdint>
#include <optional>

#include "fake/routine_performer.hpp"
#include "io/joint_map.hpp"
#include "model/human_model.hpp"

namespace doppel::fake {

// The clip's postures with the body's bone lengths.
class RetargetedClip {
public:
	RetargetedClip(const io::MappedClip &clip, const model::Skeleton &body);
	int frameCount() const { return clip_->frameCount(); }
	double frameTime() const { return clip_->frameTime(); }
	// Frame i's posture on the body, its root path scaled (see above) and
	// started at @start (x, z; y ignored).
	model::Posture posture(int i, const model::Vec3 &start = model::Vec3(0.0)) const;
	double rootScale() const { return scale_; }

private:
	const io::MappedClip *clip_;
	model::Vec3 firstRoot_{0.0};
	double scale_ = 1.0;
};

class RoutineTake {
public:
	static constexpr double kBlendSeconds = 1.0;
	// @then (borrowed, may be null) must outlive the take. Without a clip
	// the take runs at @fps; with one, at the clip's frame rate.
	RoutineTake(const model::Skeleton &body, const RoutineVariant &variant, uint64_t seed,
		    const io::MappedClip *then, double fps);

	const model::Skeleton &skeleton() const { return routine_.skeleton(); }
	const RoutinePerformer &routine() const { return routine_; }
	int frameCount() const { return frames_; }
	double frameTime() const { return dt_; }
	// Time of the clip's first frame; negative without a clip.
	double clipStart() const { return clipStart_; }
	// First frame number of the clip; frameCount() without a clip.
	int clipFirstFrame() const { return clipFirst_; }
	model::Posture posture(int frame) const;

private:
	RoutinePerformer routine_;
	std::optional<RetargetedClip> clip_;
	double dt_ = 0.01;
	int frames_ = 0, routineFrames_ = 0, blendFrames_ = 0, clipFirst_ = 0;
	double clipStart_ = -1.0;
};

} // namespace doppel::fake
