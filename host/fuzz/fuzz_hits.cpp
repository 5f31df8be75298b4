// libFuzzer target: scripted hits (HITS.jsonl, doppel-host --hits). Any
// file must give hits or an InputError, never a crash; the hits it gives
// keep the file's promises: times in [0, 1e6] and not decreasing, unit
// directions, impulses in (0, 1000].
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/mman.h>
#include <unistd.h>

#include "control/library_files.hpp"
#include "io/input_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static int fd = -1;
	static std::string path;
	if (fd < 0) {
		fd = memfd_create("HITS.jsonl", 0);
		if (fd < 0)
			std::abort();
		path = "/proc/self/fd/" + std::to_string(fd);
	}
	if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
		std::abort();
	try {
		std::vector<doppel::control::Impact> hits = doppel::control::loadHits(path);
		double last = 0.0;
		for (const auto &h : hits) {
			double len = std::sqrt(h.direction.x * h.direction.x + h.direction.y * h.direction.y +
					       h.direction.z * h.direction.z);
			if (!(h.t >= 0.0 && h.t <= 1e6 && h.t >= last) || std::abs(len - 1.0) > 1e-6 ||
			    !(h.impulse > 0.0 && h.impulse <= 1000.0))
				std::abort();
			last = h.t;
		}
	} catch (const doppel::io::InputError &) {
	}
	return 0;
}
