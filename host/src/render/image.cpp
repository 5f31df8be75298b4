// render/image.cpp - see image.hpp.
#include "render/image.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include <png.h>
#include <unistd.h>

#include "render/render_error.hpp"

namespace doppel::render {

namespace {

struct FileCloser {
	void operator()(FILE *f) const
	{
		if (f)
			std::fclose(f);
	}
};

[[noreturn]] void pngError(png_structp png, png_const_charp msg)
{
	auto *where = static_cast<std::string *>(png_get_error_ptr(png));
	*where = msg ? msg : "libpng error";
	png_longjmp(png, 1);
}

void pngWarning(png_structp, png_const_charp) {}

} // namespace

void writePng(const Image &img, const std::string &path)
{
	if (img.width <= 0 || img.height <= 0 || img.rgba.size() != size_t(img.width) * size_t(img.height) * 4)
		throw RenderError(path + ": empty or inconsistent image");
	std::string tmp = path + ".tmp" + std::to_string(::getpid());
	std::unique_ptr<FILE, FileCloser> f(std::fopen(tmp.c_str(), "wb"));
	if (!f)
		throw RenderError(path + ": cannot create it (" + std::strerror(errno) + ")");
	std::string err;
	png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, pngError, pngWarning);
	png_infop info = png ? png_create_info_struct(png) : nullptr;
	if (!png || !info) {
		png_destroy_write_struct(&png, nullptr);
		std::remove(tmp.c_str());
		throw RenderError(path + ": out of memory in libpng");
	}
	std::vector<uint8_t> row(size_t(img.width) * 3);
	if (setjmp(png_jmpbuf(png))) {
		png_destroy_write_struct(&png, &info);
		f.reset();
		std::remove(tmp.c_str());
		throw RenderError(path + ": " + err);
	}
	png_init_io(png, f.get());
	png_set_IHDR(png, info, png_uint_32(img.width), png_uint_32(img.height), 8, PNG_COLOR_TYPE_RGB,
		     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
	png_write_info(png, info);
	for (int y = 0; y < img.height; ++y) {
		const uint8_t *src = img.at(0, y);
		for (int x = 0; x < img.width; ++x) {
			row[size_t(x) * 3 + 0] = src[x * 4 + 0];
			row[size_t(x) * 3 + 1] = src[x * 4 + 1];
			row[size_t(x) * 3 + 2] = src[x * 4 + 2];
		}
		png_write_row(png, row.data());
	}
	png_write_end(png, nullptr);
	png_destroy_write_struct(&png, &info);
	FILE *raw = f.release();
	bool ok = std::fflush(raw) == 0 && ::fsync(fileno(raw)) == 0;
	int saved = errno;
	ok = (std::fclose(raw) == 0) && ok;
	if (!ok) {
		std::remove(tmp.c_str());
		throw RenderError(path + ": write failed (" + std::string(std::strerror(saved ? saved : errno)) + ")");
	}
	if (std::rename(tmp.c_str(), path.c_str()) != 0) {
		saved = errno;
		std::remove(tmp.c_str());
		throw RenderError(path + ": rename: " + std::strerror(saved));
	}
}

Image readPng(const std::string &path)
{
	std::unique_ptr<FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
	if (!f)
		throw RenderError(path + ": " + std::strerror(errno));
	uint8_t sig[8] = {};
	if (std::fread(sig, 1, 8, f.get()) != 8 || png_sig_cmp(sig, 0, 8) != 0)
		throw RenderError(path + ": not a PNG file");
	std::string err;
	png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, pngError, pngWarning);
	png_infop info = png ? png_create_info_struct(png) : nullptr;
	if (!png || !info) {
		png_destroy_read_struct(&png, nullptr, nullptr);
		throw RenderError(path + ": out of memory in libpng");
	}
	Image img;
	if (setjmp(png_jmpbuf(png))) {
		png_destroy_read_struct(&png, &info, nullptr);
		throw RenderError(path + ": " + err);
	}
	png_init_io(png, f.get());
	png_set_sig_bytes(png, 8);
	png_set_user_limits(png, 16384, 16384);
	png_read_info(png, info);
	png_set_expand(png);
	png_set_strip_16(png);
	png_set_gray_to_rgb(png);
	png_set_add_alpha(png, 0xff, PNG_FILLER_AFTER);
	png_read_update_info(png, info);
	int w = int(png_get_image_width(png, info)), h = int(png_get_image_height(png, info));
	if (png_get_rowbytes(png, info) != size_t(w) * 4) {
		png_destroy_read_struct(&png, &info, nullptr);
		throw RenderError(path + ": unsupported PNG layout");
	}
	img = Image(w, h);
	std::vector<png_bytep> rows(static_cast<size_t>(h));
	for (int y = 0; y < h; ++y)
		rows[size_t(y)] = img.at(0, y);
	png_read_image(png, rows.data());
	png_read_end(png, nullptr);
	png_destroy_read_struct(&png, &info, nullptr);
	return img;
}

Image contactSheet(const std::vector<Image> &images, int columns, int thumbWidth)
{
	if (images.empty() || columns < 1 || thumbWidth < 1 || images[0].width < 1)
		return Image();
	int thumbHeight = std::max(1, int(double(images[0].height) * thumbWidth / images[0].width + 0.5));
	int n = int(images.size());
	int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
	Image sheet(cols * thumbWidth, rows * thumbHeight);
	for (uint8_t *p = sheet.rgba.data(); p < sheet.rgba.data() + sheet.rgba.size(); p += 4)
		p[0] = p[1] = p[2] = 24, p[3] = 255;
	for (int i = 0; i < n; ++i) {
		const Image &src = images[size_t(i)];
		if (src.width < 1 || src.height < 1)
			continue;
		int ox = (i % cols) * thumbWidth, oy = (i / cols) * thumbHeight;
		for (int y = 0; y < thumbHeight; ++y) {
			int y0 = y * src.height / thumbHeight, y1 = std::max(y0 + 1, (y + 1) * src.height / thumbHeight);
			for (int x = 0; x < thumbWidth; ++x) {
				int x0 = x * src.width / thumbWidth, x1 = std::max(x0 + 1, (x + 1) * src.width / thumbWidth);
				unsigned sum[4] = {0, 0, 0, 0}, cnt = 0;
				for (int sy = y0; sy < std::min(y1, src.height); ++sy)
					for (int sx = x0; sx < std::min(x1, src.width); ++sx, ++cnt)
						for (int c = 0; c < 4; ++c)
							sum[c] += src.at(sx, sy)[c];
				uint8_t *d = sheet.at(ox + x, oy + y);
				for (int c = 0; c < 4; ++c)
					d[c] = uint8_t(cnt ? sum[c] / cnt : 0);
			}
		}
	}
	return sheet;
}

} // namespace doppel::render
