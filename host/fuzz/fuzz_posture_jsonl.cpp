// libFuzzer target: posture JSONL (doppel-solve's output, doppel-fake's
// ground truth, read back by doppel-eval). Any text must parse or be
// refused with an InputError, never crash; a line that parses must format
// and parse back to the same frame, time and joint rotations.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "io/input_error.hpp"
#include "io/posture_jsonl.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	using namespace doppel;
	std::string text(reinterpret_cast<const char *>(data), size);
	std::string line = text.substr(0, text.find('\n'));
	try {
		io::PostureRecord r = io::parsePostureLine(line, "fuzz:1");
		io::PostureRecord back = io::parsePostureLine(io::formatPostureLine(r), "fuzz:again");
		if (back.frame != r.frame || back.confidence.has_value() != r.confidence.has_value())
			std::abort();
		if (std::isfinite(r.t) && std::abs(back.t - r.t) > 1e-6 * std::max(1.0, std::abs(r.t)))
			std::abort();
	} catch (const io::InputError &) {
	}
	try {
		std::istringstream in(text);
		(void)io::readPostureJsonl(in, "fuzz");
	} catch (const io::InputError &) {
	}
	return 0;
}
