#include "doppel/calib/image_io.h"

#include "doppel/calib/error.h"
#include "doppel/calib_check.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <filesystem>
#include <set>

namespace fs = std::filesystem;

namespace doppel::calib
{

namespace
{

// Width and height from a PNG's IHDR or a binary PGM's header, read before
// decoding so that no file makes the decoder allocate for a huge image.
// False when the header is neither.
bool imageSize(const std::string &path, long &w, long &h)
{
	std::ifstream f(path, std::ios::binary);
	unsigned char b[24] = {};
	f.read(reinterpret_cast<char *>(b), sizeof b);
	static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
	if (f.gcount() == 24 && std::equal(png, png + 8, b)) {
		auto be32 = [&](int o) {
			return (long(b[o]) << 24) | (long(b[o + 1]) << 16) | (long(b[o + 2]) << 8) | long(b[o + 3]);
		};
		w = be32(16);
		h = be32(20);
		return true;
	}
	if (f.gcount() >= 2 && b[0] == 'P' && (b[1] == '5' || b[1] == '2')) {
		f.clear();
		f.seekg(2);
		long v[2] = {-1, -1};
		for (long &x : v) {
			int c = f.get();
			while (c == '#' || std::isspace(c)) {
				if (c == '#')
					while (c != '\n' && c != EOF)
						c = f.get();
				c = f.get();
			}
			if (!std::isdigit(c))
				return false;
			x = 0;
			while (std::isdigit(c) && x < 1000000000) {
				x = 10 * x + (c - '0');
				c = f.get();
			}
		}
		w = v[0];
		h = v[1];
		return true;
	}
	return false;
}

} // namespace

cv::Mat loadGray(const std::string &path)
{
	std::error_code ec;
	if (fs::is_directory(path, ec))
		throw Error(path + ": is a directory, not an image");
	if (!fs::is_regular_file(path, ec))
		throw Error(path + ": image not found");
	long w = 0, h = 0;
	if (!imageSize(path, w, h))
		throw Error(path + ": not a readable PGM or PNG image");
	if (w < 1 || h < 1 || w > DOPPEL_CALIB_MAX_SIDE || h > DOPPEL_CALIB_MAX_SIDE)
		throw Error(path + ": size " + std::to_string(w) + "x" + std::to_string(h) +
		            " outside 1.." + std::to_string(DOPPEL_CALIB_MAX_SIDE) + " per side");
	cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
	if (m.empty())
		throw Error(path + ": not a readable PGM or PNG image");
	if (m.depth() != CV_8U)
		throw Error(path + ": pixel depth: expected 8-bit, got " +
		            std::to_string(8 * m.elemSize1()) + "-bit");
	if (m.channels() != 1)
		throw Error(path + ": channels: expected 1 (grayscale), got " +
		            std::to_string(m.channels()));
	return m;
}

std::vector<int> FrameFolder::frameNumbers() const
{
	std::set<int> s;
	for (const auto &[cam, fr] : frames)
		for (const auto &[n, p] : fr)
			s.insert(n);
	return {s.begin(), s.end()};
}

namespace
{

bool allDigits(const std::string &s)
{
	if (s.empty() || s.size() > 9)
		return false;
	for (char c : s)
		if (!std::isdigit(static_cast<unsigned char>(c)))
			return false;
	return true;
}

} // namespace

FrameFolder scanFrameFolder(const std::string &dir)
{
	std::error_code ec;
	if (!fs::is_directory(dir, ec))
		throw Error(dir + ": frame folder not found");
	FrameFolder ff;
	ff.dir = dir;
	for (const auto &e : fs::directory_iterator(dir)) {
		const std::string name = e.path().filename().string();
		if (!e.is_directory() || name.size() < 4 || name.compare(0, 3, "cam") != 0 ||
		    !allDigits(name.substr(3)))
			continue;
		const int cam = std::stoi(name.substr(3));
		auto &fr = ff.frames[cam];
		for (const auto &f : fs::directory_iterator(e.path())) {
			const std::string stem = f.path().stem().string(),
			                  ext = f.path().extension().string();
			if (!f.is_regular_file() || (ext != ".pgm" && ext != ".png") ||
			    !allDigits(stem))
				continue;
			const int n = std::stoi(stem);
			if (fr.count(n))
				throw Error(f.path().string() + ": frame " + std::to_string(n) +
				            " exists as both .pgm and .png");
			fr[n] = f.path().string();
		}
		if (fr.empty())
			throw Error(e.path().string() +
			            ": no frames (expected NNNNNN.pgm or NNNNNN.png)");
		ff.cameras.push_back(cam);
	}
	if (ff.cameras.empty())
		throw Error(dir + ": no camera folders (expected " + dir +
		            "/cam0/000000.pgm, ...)");
	std::sort(ff.cameras.begin(), ff.cameras.end());
	return ff;
}

} // namespace doppel::calib
