#include "fake/routine_take.hpp"

#include <cmath>

namespace doppel::fake {

using namespace model;

namespace {

// Standing hip height of a skeleton: the hip joints over the toe joints
// with straight legs (what the root's height scales with).
double hipHeight(const Skeleton &s)
{
	return glm::length(s.offset[kLShin]) + glm::length(s.offset[kLFoot]) - s.offset[kLToe].y;
}

} // namespace

RetargetedClip::RetargetedClip(const io::MappedClip &clip, const Skeleton &body) : clip_(&clip)
{
	scale_ = hipHeight(body) / hipHeight(clip.skeleton());
	firstRoot_ = clip.posture(0).rootPosition;
}

Posture RetargetedClip::posture(int i, const Vec3 &start) const
{
	Posture m = clip_->posture(i);
	const Vec3 p = m.rootPosition;
	m.rootPosition = Vec3(start.x + (p.x - firstRoot_.x) * scale_, p.y * scale_, start.z + (p.z - firstRoot_.z) * scale_);
	return m;
}

RoutineTake::RoutineTake(const Skeleton &body, const RoutineVariant &variant, uint64_t seed,
			 const io::MappedClip *then, double fps)
    : routine_(body, variant, seed)
{
	dt_ = then ? then->frameTime() : 1.0 / fps;
	routineFrames_ = static_cast<int>(std::ceil(routine_.duration() / dt_));
	frames_ = routineFrames_;
	clipFirst_ = frames_;
	if (then) {
		clip_.emplace(*then, body);
		blendFrames_ = static_cast<int>(std::ceil(kBlendSeconds / dt_));
		clipFirst_ = routineFrames_ + blendFrames_;
		clipStart_ = clipFirst_ * dt_;
		frames_ = clipFirst_ + clip_->frameCount();
	}
}

Posture RoutineTake::posture(int frame) const
{
	if (frame < routineFrames_ || !clip_)
		return routine_.posture(frame * dt_);
	const Posture rest = routine_.posture(routineFrames_ * dt_);
	const Vec3 start = rest.rootPosition;
	if (frame >= clipFirst_)
		return clip_->posture(std::min(frame - clipFirst_, clip_->frameCount() - 1), start);
	// Blend from the routine's last rest to the clip's first frame.
	const Posture first = clip_->posture(0, start);
	double s = static_cast<double>(frame - routineFrames_ + 1) / static_cast<double>(blendFrames_ + 1);
	s = s * s * (3.0 - 2.0 * s);
	Posture m;
	m.rootPosition = rest.rootPosition + (first.rootPosition - rest.rootPosition) * s;
	m.rootRotation = rotvecSlerp(rest.rootRotation, first.rootRotation, s);
	for (int j = 0; j < kJointCount; ++j)
		m.joints[j] = rotvecSlerp(rest.joints[j], first.joints[j], s);
	return m;
}

} // namespace doppel::fake
