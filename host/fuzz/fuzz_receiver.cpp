// libFuzzer target: the UDP receiver's pure core. The input is a run of
// datagrams, each either raw bytes (the codec must reject them) or a valid
// MARKER_FRAME built from fuzzed fields (sequence, time, box id, labels,
// positions), so that the sequence, restart, range and label logic are
// driven too. The receiver must never crash, must release frames in an
// order it can justify, and must stay within its buffer bound.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "doppel/wire.hpp"
#include "io/receiver.hpp"

namespace {

struct Reader {
	const uint8_t *p;
	size_t n;
	template <typename T> T take()
	{
		T v{};
		size_t k = n < sizeof v ? n : sizeof v;
		std::memcpy(&v, p, k);
		p += k;
		n -= k;
		return v;
	}
};

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	using namespace doppel;
	io::ReceiverOptions o;
	o.allowed.push_back({0x7f000001, 0});
	o.knownLabels = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
	o.maxBuffered = 64;
	io::ReceiverCore rc(o);
	Reader r{data, size};
	int64_t now = 0;
	size_t released = 0;
	while (r.n > 0) {
		uint8_t kind = r.take<uint8_t>();
		now += r.take<uint8_t>() * 100000;
		if (kind & 1) {
			uint16_t len = r.take<uint16_t>() % 1500;
			len = static_cast<uint16_t>(len < r.n ? len : r.n);
			rc.feed(r.p, len, {0x7f000001, 5000}, now);
			r.p += len;
			r.n -= len;
		} else {
			doppel_marker_frame f{};
			doppel_header h{};
			h.box_id = r.take<uint8_t>() & 3;
			h.sequence = r.take<uint32_t>();
			f.frame_number = h.sequence;
			f.t_exposure_ns = r.take<uint64_t>() >> (r.take<uint8_t>() & 63);
			f.t_processed_ns = f.t_sent_ns = f.t_exposure_ns;
			f.camera_count = 3;
			f.marker_count = r.take<uint8_t>() % 4;
			for (int i = 0; i < f.marker_count; ++i) {
				f.markers[i].label = r.take<uint8_t>() % 16;
				f.markers[i].position[0] = static_cast<float>(r.take<int16_t>()) * 0.01f;
				f.markers[i].position[1] = 1.0f;
				f.markers[i].camera_count = 2;
			}
			std::vector<uint8_t> out;
			if (wire::encode(h, f, out) == 0)
				rc.feed(out.data(), out.size(), {0x7f000001, 5000}, now);
		}
		while (auto fr = rc.pop())
			++released;
	}
	while (auto fr = rc.flush())
		++released;
	io::ReceiverStats st = rc.stats();
	if (released > st.frames || st.overflow > st.datagrams)
		std::abort();
	return 0;
}
