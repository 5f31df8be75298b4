// capd_board_views OUT: renders the calibration tests' synthetic 3-camera
// booth (board views, tests/unit/calibration-rig/booth_scene.h; their cached
// fixture, rendered once per build tree under its lock) and copies into the
// frame folder OUT the views in which all three cameras see the board, so
// that doppel-calib capture sees it in every camera whichever frames the
// daemon's images backend happens to be playing when the snapshots are
// taken. Prints OUT.
#include "booth_scene.h"

#include <cstdio>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;

int main(int argc, char **argv)
{
	using namespace doppel::calib::test;
	if (argc != 2) {
		std::fprintf(stderr, "usage: capd_board_views OUT\n");
		return 2;
	}
	const std::string fixture = renderBoothScene(makeBoothScene(), fixtureRoot() + "/booth");
	const std::string out = argv[1];
	// Views 12 and 20 of the scene face the middle of the rig: every camera
	// sees all 20 tags in both (checked with doppel-calib detect). Every frame
	// of the folder is one of them, so the snapshots' timing cannot matter
	// (a 5-frame loop snapshotted every 5 frames always returned frame 0).
	const int views[] = {12, 20, 12, 20, 12};
	fs::remove_all(out);
	for (int c = 0; c < 3; ++c) {
		fs::create_directories(out + "/cam" + std::to_string(c));
		for (int k = 0; k < 5; ++k) {
			char from[64], to[64];
			std::snprintf(from, sizeof from, "/cam%d/%06d.pgm", c, views[k]);
			std::snprintf(to, sizeof to, "/cam%d/%06d.pgm", c, k);
			fs::copy_file(fixture + from, out + to, fs::copy_options::overwrite_existing);
		}
	}
	fs::copy_file(fixture + "/board.json", out + "/board.json", fs::copy_options::overwrite_existing);
	std::printf("%s\n", out.c_str());
	return 0;
}
