// app/keys.hpp - doppel-host's keyboard: which key does what, the help text
// (--help and the HUD notes), and the view toggles. Pure: GLFW key codes in,
// actions out; nothing here touches a window.
#pragma once

#include <string>
#include <vector>

#include "render/follow_camera.hpp"
#include "render/frame.hpp"

namespace doppel::app {

enum class Action {
	kNone,
	kQuit,
	kToggleView,      // third person <-> first person
	kToggleMarkers,
	kToggleBalance,   // XcoM, CoM and the support polygon
	kToggleContacts,
	kToggleWeights,
	kToggleHud,
	kTestHit,         // a medium hit on the avatar's chest from the front
	kBigHit,          // a large one (it falls)
	kReset,           // avatar back onto the player's input, opponent restarted
	kOpponentLeft,    // shove the opponent 0.3 m, in the avatar's frame
	kOpponentRight,
	kOpponentCloser,
	kOpponentFarther,
	kOpponentPause,   // the opponent holds still (no attacks) / resumes
};

// The action of a key press (GLFW_KEY_*, GLFW_MOD_*); kNone for others.
Action actionForKey(int key, int mods);

// Actions that change what the viewer shows (view toggles and the camera
// mode) and nothing in the session.
bool isViewAction(Action a);
// Applies a view action to the toggles and the camera. Returns false for
// any other action (nothing changed).
bool applyViewAction(Action a, render::ViewOptions &view, render::FollowCamera &camera);

struct KeyHelp {
	const char *keys;
	const char *what;
};
// Every binding, in the order --help lists them.
const std::vector<KeyHelp> &keyBindings();
// "  T          test hit ..." lines for --help.
std::string keyHelpText();
// Two or three short lines for the HUD's notes.
std::vector<std::string> keyHelpNotes();

} // namespace doppel::app
