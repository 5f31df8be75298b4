// app/log_line.hpp - one line of doppel-host's evaluation log per
// controller step (the contract of issue 11; fields in
// host/src/control/README.md).
#pragma once

#include <string>

#include "control/coordinator.hpp"
#include "control/opponent.hpp"

namespace doppel::app {

// The opponent as logged: its pose in the world and its mode.
struct OpponentLog {
	const model::Pose *pose = nullptr;
	control::Opponent::Mode mode = control::Opponent::Mode::kWait;
};

const char *opponentModeName(control::Opponent::Mode m); // "approach", "attack", "wait"

// The step's line, ending in '\n'. @opponent null: no "opponent" key.
std::string logLine(const control::AvatarStatus &s, const control::MotionLibrary &lib,
		    const OpponentLog *opponent, int hitsApplied);

// The clip the avatar plays (the stand-up clip while standing up), or
// empty when none.
std::string playingClip(const control::AvatarStatus &s, const control::MotionLibrary &lib);

} // namespace doppel::app
