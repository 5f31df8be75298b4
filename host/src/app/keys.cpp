#include "app/keys.hpp"

#include <GLFW/glfw3.h>

namespace doppel::app {

Action actionForKey(int key, int mods)
{
	const bool shift = (mods & GLFW_MOD_SHIFT) != 0;
	switch (key) {
	case GLFW_KEY_ESCAPE:
	case GLFW_KEY_Q: return Action::kQuit;
	case GLFW_KEY_V: return Action::kToggleView;
	case GLFW_KEY_M: return Action::kToggleMarkers;
	case GLFW_KEY_B: return Action::kToggleBalance;
	case GLFW_KEY_C: return Action::kToggleContacts;
	case GLFW_KEY_W: return Action::kToggleWeights;
	case GLFW_KEY_H: return Action::kToggleHud;
	case GLFW_KEY_T: return shift ? Action::kBigHit : Action::kTestHit;
	case GLFW_KEY_R: return Action::kReset;
	case GLFW_KEY_LEFT: return Action::kOpponentLeft;
	case GLFW_KEY_RIGHT: return Action::kOpponentRight;
	case GLFW_KEY_UP: return Action::kOpponentCloser;
	case GLFW_KEY_DOWN: return Action::kOpponentFarther;
	case GLFW_KEY_P: return Action::kOpponentPause;
	default: return Action::kNone;
	}
}

bool isViewAction(Action a)
{
	switch (a) {
	case Action::kToggleView:
	case Action::kToggleMarkers:
	case Action::kToggleBalance:
	case Action::kToggleContacts:
	case Action::kToggleWeights:
	case Action::kToggleHud: return true;
	default: return false;
	}
}

bool applyViewAction(Action a, render::ViewOptions &view, render::FollowCamera &camera)
{
	switch (a) {
	case Action::kToggleView: camera.toggleMode(); return true;
	case Action::kToggleMarkers: view.markers = !view.markers; return true;
	case Action::kToggleBalance: view.balance = !view.balance; return true;
	case Action::kToggleContacts: view.contacts = !view.contacts; return true;
	case Action::kToggleWeights: view.weights = !view.weights; return true;
	case Action::kToggleHud: view.hud = !view.hud; return true;
	default: return false;
	}
}

const std::vector<KeyHelp> &keyBindings()
{
	static const std::vector<KeyHelp> k = {
		{"arrows", "shove the opponent left/right/closer/farther (0.3 m)"},
		{"P", "pause / resume the opponent"},
		{"T", "test hit on the avatar's chest (45 N s, from the front)"},
		{"Shift+T", "big hit (110 N s: a fall and the stand-up)"},
		{"R", "reset: avatar onto the player, opponent restarted"},
		{"V", "view: third person / first person"},
		{"M", "overlay: markers"},
		{"B", "overlay: XcoM, CoM and the support polygon"},
		{"C", "overlay: contacts (locked feet, hits)"},
		{"W", "overlay: blending weights on the body"},
		{"H", "HUD on / off"},
		{"Q, Esc", "quit"},
	};
	return k;
}

std::string keyHelpText()
{
	std::string o;
	for (const KeyHelp &k : keyBindings()) {
		std::string keys = k.keys;
		keys.resize(std::max<size_t>(keys.size(), 9), ' ');
		o += "  " + keys + "  " + k.what + "\n";
	}
	return o;
}

std::vector<std::string> keyHelpNotes()
{
	return {"arrows shove opponent  P pause it  T hit  Shift+T big hit  R reset",
		"V view  M markers  B balance  C contacts  W weights  H HUD  Q quit"};
}

} // namespace doppel::app
