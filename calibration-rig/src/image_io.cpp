#include "doppel/calib/image_io.h"

#include "doppel/calib/error.h"
#include "doppel/calib_check.h"

#include <opencv2/core.hpp>
#include <png.h>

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

// Our own PGM and PNG (libpng's simplified API) readers rather than
// cv::imread: the size is checked before anything is allocated, and a
// broken file gives one error of ours instead of the decoder's own lines on
// stderr.
void checkSize(const std::string &path, long w, long h)
{
	if (w < 1 || h < 1 || w > DOPPEL_CALIB_MAX_SIDE || h > DOPPEL_CALIB_MAX_SIDE)
		throw Error(path + ": size " + std::to_string(w) + "x" + std::to_string(h) +
		            " outside 1.." + std::to_string(DOPPEL_CALIB_MAX_SIDE) + " per side");
}

cv::Mat readPgm(const std::string &path, std::ifstream &f)
{
	f.seekg(2);
	long v[3] = {-1, -1, -1}; // width, height, maxval
	for (long &x : v) {
		int c = f.get();
		while (c == '#' || std::isspace(c)) {
			if (c == '#')
				while (c != '\n' && c != EOF)
					c = f.get();
			c = f.get();
		}
		if (!std::isdigit(c))
			throw Error(path + ": bad PGM header");
		x = 0;
		while (std::isdigit(c) && x < 1000000000) {
			x = 10 * x + (c - '0');
			c = f.get();
		}
	}
	checkSize(path, v[0], v[1]);
	if (v[2] < 1 || v[2] > 65535)
		throw Error(path + ": bad PGM header (maxval " + std::to_string(v[2]) + ")");
	if (v[2] > 255)
		throw Error(path + ": pixel depth: expected 8-bit, got 16-bit");
	cv::Mat m(static_cast<int>(v[1]), static_cast<int>(v[0]), CV_8UC1);
	const std::streamsize n = static_cast<std::streamsize>(m.total());
	f.read(reinterpret_cast<char *>(m.data), n);
	if (f.gcount() != n)
		throw Error(path + ": PGM pixel data truncated (" + std::to_string(f.gcount()) + " of " +
		            std::to_string(n) + " bytes)");
	return m;
}

cv::Mat readPng(const std::string &path)
{
	png_image pi{};
	pi.version = PNG_IMAGE_VERSION;
	if (!png_image_begin_read_from_file(&pi, path.c_str()))
		throw Error(path + ": not a readable PNG (" + pi.message + ")");
	struct Free {
		png_image *p;
		~Free() { png_image_free(p); }
	} guard{&pi};
	checkSize(path, static_cast<long>(pi.width), static_cast<long>(pi.height));
	if (pi.format & PNG_FORMAT_FLAG_LINEAR)
		throw Error(path + ": pixel depth: expected 8-bit, got 16-bit");
	if (PNG_IMAGE_SAMPLE_CHANNELS(pi.format) != 1)
		throw Error(path + ": channels: expected 1 (grayscale), got " +
		            std::to_string(PNG_IMAGE_SAMPLE_CHANNELS(pi.format)));
	pi.format = PNG_FORMAT_GRAY;
	cv::Mat m(static_cast<int>(pi.height), static_cast<int>(pi.width), CV_8UC1);
	if (!png_image_finish_read(&pi, nullptr, m.data, static_cast<png_int_32>(m.step), nullptr))
		throw Error(path + ": not a readable PNG (" + pi.message + ")");
	return m;
}

} // namespace

cv::Mat loadGray(const std::string &path)
{
	std::error_code ec;
	if (fs::is_directory(path, ec))
		throw Error(path + ": is a directory, not an image");
	if (!fs::is_regular_file(path, ec))
		throw Error(path + ": image not found");
	std::ifstream f(path, std::ios::binary);
	unsigned char sig[8] = {};
	f.read(reinterpret_cast<char *>(sig), sizeof sig);
	static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
	if (f.gcount() == 8 && std::equal(png, png + 8, sig))
		return readPng(path);
	if (f.gcount() >= 2 && sig[0] == 'P' && sig[1] == '5') {
		f.clear();
		return readPgm(path, f);
	}
	throw Error(path + ": not a readable PGM (P5) or PNG image");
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
