// capd_board_views: renders the calibration tests' synthetic 3-camera booth
// (board views, tests/unit/calibration-rig/booth_scene.h) as a frame folder
// and prints its path, for doppel-capd's images backend to play to
// doppel-calib capture. The folder is the calibration tests' own cached
// fixture (rendered once per build tree, atomically).
#include "booth_scene.h"

#include <cstdio>

int main()
{
	using namespace doppel::calib::test;
	const std::string dir = renderBoothScene(makeBoothScene(), fixtureRoot() + "/booth");
	std::printf("%s\n", dir.c_str());
	return 0;
}
