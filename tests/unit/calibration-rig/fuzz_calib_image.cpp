// libFuzzer target: doppel-calib's image reader (loadGray: the header check,
// then OpenCV's decoder). Any bytes must give an 8-bit grayscale image of
// at most DOPPEL_CALIB_MAX_SIDE per side or a doppel::calib::Error, never a
// crash or a huge allocation. The bytes go through a file, as in use.
#include "doppel/calib/error.h"
#include "doppel/calib/image_io.h"
#include "doppel/calib_check.h"

#include <opencv2/core/utils/logger.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	static const std::string path = [] {
		cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
		return "/tmp/doppel-fuzz-calib-image-" + std::to_string(::getpid());
	}();
	std::FILE *f = std::fopen(path.c_str(), "wb");
	if (!f)
		return 0;
	std::fwrite(data, 1, size, f);
	std::fclose(f);
	try {
		cv::Mat m = doppel::calib::loadGray(path);
		if (m.cols > DOPPEL_CALIB_MAX_SIDE || m.rows > DOPPEL_CALIB_MAX_SIDE || m.channels() != 1)
			std::abort();
	} catch (const doppel::calib::Error &) {
	}
	return 0;
}
