// libFuzzer target: joint map files (doppel-jointmap JSON, --jointmap). Any
// text must parse or be refused with an InputError, never crash; a map that
// parses is then resolved against a real CMU clip (three frames of 09_01),
// which must give a mapped clip or an InputError naming the missing joint.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "io/bvh.hpp"
#include "io/input_error.hpp"
#include "io/joint_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	using namespace doppel;
	static const io::BvhClip clip = io::loadBvh(DOPPEL_SOURCE_DIR "/tests/fuzz/corpus/bvh/cmu_09_01_3frames.bvh");
	std::string text(reinterpret_cast<const char *>(data), size);
	io::JointMap map;
	try {
		map = io::parseJointMap(text, "fuzz.json");
	} catch (const io::InputError &) {
		return 0;
	}
	if (!(map.scale > 0.0) || !std::isfinite(map.scale) || map.dropFirstFrames < 0)
		std::abort(); // the parser promised a usable scale and count
	try {
		io::MappedClip mc(clip, map, "fuzz.bvh");
		for (int i = 0; i < mc.frameCount() && i < 2; ++i) {
			(void)mc.pose(i);
			(void)mc.posture(i);
		}
	} catch (const io::InputError &) {
	}
	return 0;
}
