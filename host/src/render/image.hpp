// render/image.hpp - an RGBA8 picture, PNG files and a contact sheet.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace doppel::render {

// Rows top to bottom, 4 bytes per pixel (R, G, B, A).
struct Image {
	int width = 0;
	int height = 0;
	std::vector<uint8_t> rgba;

	Image() = default;
	Image(int w, int h) : width(w), height(h), rgba(size_t(w) * size_t(h) * 4, 0) {}
	uint8_t *at(int x, int y) { return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4; }
	const uint8_t *at(int x, int y) const { return rgba.data() + (size_t(y) * size_t(width) + size_t(x)) * 4; }
};

// Writes an 8-bit RGB PNG (alpha dropped), atomically: a temporary file in
// the same folder, renamed into place once complete. Throws RenderError
// "PATH: problem".
void writePng(const Image &img, const std::string &path);
// Reads an 8-bit or 16-bit, grey or RGB(A) PNG as RGBA8. Throws RenderError
// "PATH: problem" for a missing, unreadable or non-PNG file, or one larger
// than 16384 x 16384.
Image readPng(const std::string &path);

// The pictures side by side, columns per row, each scaled (box filter) to
// thumbWidth pixels wide keeping its aspect; the first picture sets the
// thumbnail height. Empty input gives an empty image.
Image contactSheet(const std::vector<Image> &images, int columns, int thumbWidth);

} // namespace doppel::render
