#include "doppel/calib/board.h"
#include "atomic_path.hpp"
#include "strict_json.hpp"

#include "doppel/calib/error.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace doppel::calib
{

namespace
{

struct FamilyEntry {
	const char *name;
	apriltag_family_t *(*create)();
	void (*destroy)(apriltag_family_t *);
};

const FamilyEntry kFamilies[] = {
        {"tag36h11", tag36h11_create, tag36h11_destroy},
        {"tag25h9", tag25h9_create, tag25h9_destroy},
        {"tag16h5", tag16h5_create, tag16h5_destroy},
};

const FamilyEntry *findFamily(const std::string &name)
{
	for (const auto &f : kFamilies)
		if (name == f.name)
			return &f;
	return nullptr;
}

constexpr double kPtPerM = 72.0 / 0.0254;
constexpr double kStrip = 0.034; // text strip height below the board, metres
constexpr double kCheckBar = 0.100;

std::string fmtMm(double m)
{
	std::ostringstream s;
	s << m * 1000.0;
	return s.str();
}

} // namespace

TagFamily::TagFamily(const std::string &name) : name_(name)
{
	const FamilyEntry *f = findFamily(name);
	if (!f) {
		std::string list;
		for (const auto &e : kFamilies)
			list += std::string(list.empty() ? "" : ", ") + e.name;
		throw Error("family: unsupported tag family \"" + name + "\" (supported: " + list +
		            ")");
	}
	fam_ = f->create();
}

TagFamily::~TagFamily()
{
	if (fam_)
		findFamily(name_)->destroy(fam_);
}

int TagFamily::codeCount() const
{
	return static_cast<int>(fam_->ncodes);
}
int TagFamily::widthAtBorder() const
{
	return fam_->width_at_border;
}
int TagFamily::totalWidth() const
{
	return fam_->total_width;
}

std::vector<std::string> TagFamily::supported()
{
	std::vector<std::string> v;
	for (const auto &f : kFamilies)
		v.push_back(f.name);
	return v;
}

std::vector<uint8_t> TagFamily::bitmap(int id) const
{
	const int w = fam_->width_at_border;
	std::vector<uint8_t> bm(static_cast<size_t>(w * w), 0); // border ring stays black
	const uint64_t code = fam_->codes[id];
	// Bit i (MSB first) sits at (bit_x[i], bit_y[i]) in border-square cells;
	// libapriltag decodes a bright cell as 1 (quad_decode compares v > thresh).
	for (uint32_t i = 0; i < fam_->nbits; ++i) {
		const int bit = static_cast<int>((code >> (fam_->nbits - 1 - i)) & 1u);
		bm[fam_->bit_y[i] * w + fam_->bit_x[i]] = static_cast<uint8_t>(bit);
	}
	return bm;
}

int Board::indexOf(int id) const
{
	const int i = id - spec.firstId;
	return (i >= 0 && i < static_cast<int>(tags.size())) ? i : -1;
}

double Board::gridWidth() const
{
	return spec.cols * spec.tagSize + (spec.cols - 1) * spec.gap;
}
double Board::gridHeight() const
{
	return spec.rows * spec.tagSize + (spec.rows - 1) * spec.gap;
}

Board makeBoard(const BoardSpec &spec)
{
	TagFamily fam(spec.family);
	if (spec.rows < 1 || spec.rows > 50)
		throw Error("rows: " + std::to_string(spec.rows) + " out of range 1..50");
	if (spec.cols < 1 || spec.cols > 50)
		throw Error("cols: " + std::to_string(spec.cols) + " out of range 1..50");
	if (!(spec.tagSize >= 0.005 && spec.tagSize <= 1.0))
		throw Error("tag size: " + fmtMm(spec.tagSize) + " mm out of range 5..1000 mm");
	const double cell = spec.tagSize / fam.widthAtBorder();
	if (!(spec.gap >= 2 * cell - 1e-12) || spec.gap > 1.0)
		throw Error("gap: " + fmtMm(spec.gap) + " mm out of range " + fmtMm(2 * cell) +
		            "..1000 mm (at least two tag cells of white between tags)");
	const int n = spec.rows * spec.cols;
	if (spec.firstId < 0 || spec.firstId + n > fam.codeCount())
		throw Error("first id: ids " + std::to_string(spec.firstId) + ".." +
		            std::to_string(spec.firstId + n - 1) + " exceed " + spec.family +
		            " (0.." + std::to_string(fam.codeCount() - 1) + ")");
	Board b;
	b.spec = spec;
	b.margin = std::max(spec.gap, 2 * cell);
	b.width = b.gridWidth() + 2 * b.margin;
	b.height = b.gridHeight() + 2 * b.margin;
	const double pitch = spec.tagSize + spec.gap;
	const double h = spec.tagSize / 2;
	for (int r = 0; r < spec.rows; ++r)
		for (int c = 0; c < spec.cols; ++c) {
			BoardTag t;
			t.id = spec.firstId + r * spec.cols + c;
			t.row = r;
			t.col = c;
			const double bx = (c - (spec.cols - 1) / 2.0) * pitch;
			const double by = ((spec.rows - 1) / 2.0 - r) * pitch;
			t.corners = {Eigen::Vector3d(bx - h, by - h, 0),
			             Eigen::Vector3d(bx + h, by - h, 0),
			             Eigen::Vector3d(bx + h, by + h, 0),
			             Eigen::Vector3d(bx - h, by + h, 0)};
			b.tags.push_back(t);
		}
	return b;
}

void saveBoardJson(const Board &b, const std::string &path)
{
	nlohmann::json j;
	j["format"] = "doppel-board";
	j["version"] = 1;
	j["family"] = b.spec.family;
	j["rows"] = b.spec.rows;
	j["cols"] = b.spec.cols;
	j["first_id"] = b.spec.firstId;
	j["tag_size_m"] = b.spec.tagSize;
	j["gap_m"] = b.spec.gap;
	j["margin_m"] = b.margin;
	j["width_m"] = b.width;
	j["height_m"] = b.height;
	j["frame"] = "origin at the centre of the tag grid; +x right, +y toward the top of the "
	             "page, +z out of the printed face; metres; corners have z = 0";
	j["corner_order"] = "libapriltag detection order: bottom-left, bottom-right, top-right, "
	                    "top-left of each tag as printed (counter-clockwise about +z)";
	j["tags"] = nlohmann::json::array();
	for (const auto &t : b.tags) {
		nlohmann::json jt;
		jt["id"] = t.id;
		jt["row"] = t.row;
		jt["col"] = t.col;
		for (const auto &c : t.corners)
			jt["corners"].push_back({c.x(), c.y(), c.z()});
		j["tags"].push_back(jt);
	}
	writeTextAtomically(path, j.dump(1) + "\n");
}

Board loadBoardJson(const std::string &path)
{
	std::ifstream f(path);
	if (!f)
		throw Error(path + ": cannot open board file");
	const std::string text((std::istreambuf_iterator<char>(f)),
	                       std::istreambuf_iterator<char>());
	return parseBoardJson(text, path);
}

Board parseBoardJson(const std::string &text, const std::string &path)
{
	const nlohmann::json j = parseStrictJson(text, path);
	auto need = [&](const char *key) -> const nlohmann::json & {
		if (!j.is_object() || !j.contains(key))
			throw Error(path + ": " + key + ": missing");
		return j[key];
	};
	if (need("format") != "doppel-board")
		throw Error(path + ": format: expected \"doppel-board\"");
	if (need("version") != 1)
		throw Error(path + ": version: expected 1");
	BoardSpec s;
	try {
		// Integers are range-checked before conversion: a float or a huge
		// value must be an error, not an out-of-range cast.
		auto integer = [&](const char *key) {
			const nlohmann::json &v = need(key);
			if (!v.is_number_integer() || v.get<int64_t>() < -1000000 ||
			    v.get<int64_t>() > 1000000)
				throw Error(path + ": " + key + ": expected an integer");
			return static_cast<int>(v.get<int64_t>());
		};
		auto number = [&](const char *key) {
			const nlohmann::json &v = need(key);
			if (!v.is_number() || !std::isfinite(v.get<double>()))
				throw Error(path + ": " + key + ": expected a number");
			return v.get<double>();
		};
		if (!need("family").is_string())
			throw Error(path + ": family: expected a string such as \"tag36h11\"");
		s.family = need("family").get<std::string>();
		s.rows = integer("rows");
		s.cols = integer("cols");
		s.firstId = integer("first_id");
		s.tagSize = number("tag_size_m");
		s.gap = number("gap_m");
	} catch (const nlohmann::json::exception &e) {
		throw Error(path + ": wrong type (" + std::string(e.what()) + ")");
	}
	Board b;
	try {
		b = makeBoard(s);
	} catch (const Error &e) {
		throw Error(path + ": " + e.what());
	}
	const auto &tags = need("tags");
	if (!tags.is_array() || tags.size() != b.tags.size())
		throw Error(path + ": tags: expected " + std::to_string(b.tags.size()) +
		            " tags for a " + std::to_string(s.rows) + "x" + std::to_string(s.cols) +
		            " board");
	for (size_t i = 0; i < tags.size(); ++i) {
		const std::string where = path + ": tags[" + std::to_string(i) + "]";
		const auto &jt = tags[i];
		if (!jt.is_object() || !jt.contains("id") || !jt["id"].is_number_integer() ||
		    jt["id"].get<int64_t>() != b.tags[i].id)
			throw Error(where + ".id: expected " + std::to_string(b.tags[i].id));
		if (!jt.contains("corners") || !jt["corners"].is_array() ||
		    jt["corners"].size() != 4)
			throw Error(where + ".corners: expected 4 points");
		for (int k = 0; k < 4; ++k) {
			const auto &p = jt["corners"][k];
			if (!p.is_array() || p.size() != 3 || !p[0].is_number() ||
			    !p[1].is_number() || !p[2].is_number())
				throw Error(where + ".corners[" + std::to_string(k) +
				            "]: expected [x, y, z]");
			const Eigen::Vector3d v(p[0].get<double>(), p[1].get<double>(),
			                        p[2].get<double>());
			if ((v - b.tags[i].corners[k]).norm() > 1e-6)
				throw Error(where + ".corners[" + std::to_string(k) +
				            "]: does not match the layout given by "
				            "rows/cols/tag_size_m/gap_m");
		}
	}
	return b;
}

std::vector<std::string> boardDescription(const Board &b)
{
	const auto &s = b.spec;
	std::ostringstream l1, l2, l3, l4;
	l1 << "Doppel calibration board: " << s.family << ", " << s.rows << " rows x " << s.cols
	   << " cols, ids " << s.firstId << ".." << s.firstId + s.rows * s.cols - 1
	   << " (row-major from top-left)";
	l2 << "Tag " << fmtMm(s.tagSize) << " mm (black border edge), gap " << fmtMm(s.gap)
	   << " mm, board " << fmtMm(b.width) << " x " << fmtMm(b.height) << " mm";
	l3 << "Origin: centre of the tag grid. +x right, +y to the top of the page, +z out of the "
	      "page. On the floor: page top points away from the screen.";
	l4 << "Print at 100% (no scaling): the bar must measure 100 mm. Booth use: print with "
	      "laser toner; colour inks are invisible in near-IR.";
	return {l1.str(), l2.str(), l3.str(), l4.str()};
}

namespace
{

// Draws the page in metres, origin top-left of the page, y down.
void drawPage(cairo_t *cr, const Board &b, const TagFamily &fam, double pageW)
{
	cairo_set_source_rgb(cr, 1, 1, 1);
	cairo_paint(cr);
	const int w = fam.widthAtBorder();
	const double cell = b.spec.tagSize / w;
	// Board frame -> page: page x = x + width/2, page y = height/2 - y.
	cairo_set_source_rgb(cr, 0, 0, 0);
	cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
	for (const auto &t : b.tags) {
		const double x0 = t.corners[3].x() + b.width / 2; // top-left corner
		const double y0 = b.height / 2 - t.corners[3].y();
		const auto bm = fam.bitmap(t.id);
		// One path per tag (box plus white cells as even-odd holes) so that
		// adjacent cells have no anti-aliasing seams.
		cairo_new_path(cr);
		cairo_rectangle(cr, x0, y0, b.spec.tagSize, b.spec.tagSize);
		for (int v = 0; v < w; ++v)
			for (int u = 0; u < w; ++u)
				if (bm[v * w + u])
					cairo_rectangle(cr, x0 + u * cell, y0 + v * cell, cell,
					                cell);
		cairo_fill(cr);
	}
	cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
	// Text strip: check bar with end ticks, then the description lines.
	const double ys = b.height + 0.004;
	const double xb = b.margin;
	cairo_set_line_width(cr, 0.0004);
	cairo_rectangle(cr, xb, ys, kCheckBar, 0.003);
	cairo_fill(cr);
	for (int mm = 0; mm <= 100; mm += 10) {
		cairo_move_to(cr, xb + mm / 1000.0, ys + 0.003);
		cairo_line_to(cr, xb + mm / 1000.0, ys + (mm % 50 == 0 ? 0.007 : 0.005));
	}
	cairo_stroke(cr);
	cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
	const auto lines = boardDescription(b);
	double size = 0.0032;
	// Shrink the text until the longest line fits the page width.
	for (;;) {
		cairo_set_font_size(cr, size);
		double widest = 0;
		for (const auto &l : lines) {
			cairo_text_extents_t ext;
			cairo_text_extents(cr, l.c_str(), &ext);
			widest = std::max(widest, ext.x_advance);
		}
		if (widest <= pageW - 2 * b.margin || size < 0.0012)
			break;
		size *= 0.9;
	}
	cairo_move_to(cr, xb + kCheckBar + 0.004, ys + 0.003);
	cairo_show_text(cr, "100 mm");
	for (size_t i = 0; i < lines.size(); ++i) {
		cairo_move_to(cr, xb, ys + 0.012 + i * size * 1.5);
		cairo_show_text(cr, lines[i].c_str());
	}
}

void checkCairo(cairo_surface_t *s, const std::string &path)
{
	if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS)
		throw Error(path + ": cannot write (" + cairo_status_to_string(cairo_surface_status(s)) +
		            ")");
}

constexpr int kMaxPreviewSide = 8192; // px: 256 MB of RGB24 at most

} // namespace

void writeBoardPrint(const Board &b, const std::string &pdfPath, const std::string &svgPath,
                     const std::string &pngPath, double previewPxPerMm)
{
	TagFamily fam(b.spec.family);
	const double pageW = std::max(b.width, kCheckBar + 0.06);
	const double pageH = b.height + kStrip;
	auto drawTo = [&](cairo_surface_t *s, double scale, const std::string &path) {
		checkCairo(s, path);
		cairo_t *cr = cairo_create(s);
		cairo_scale(cr, scale, scale);
		drawPage(cr, b, fam, pageW);
		cairo_destroy(cr);
		cairo_surface_finish(s);
		checkCairo(s, path);
	};
	const double pxPerM = previewPxPerMm * 1000.0;
	const double previewW = std::ceil(pageW * pxPerM - 1e-6), previewH = std::ceil(pageH * pxPerM - 1e-6);
	if (!pngPath.empty() && (previewW > kMaxPreviewSide || previewH > kMaxPreviewSide))
		throw Error(pngPath + ": a " + std::to_string(static_cast<long>(previewW)) + " x " +
		            std::to_string(static_cast<long>(previewH)) + " px preview is over " +
		            std::to_string(kMaxPreviewSide) + " px per side; lower the preview scale");
	if (!pdfPath.empty()) {
		AtomicPath out(pdfPath);
		cairo_surface_t *s =
		        cairo_pdf_surface_create(out.tmp().c_str(), pageW * kPtPerM, pageH * kPtPerM);
		drawTo(s, kPtPerM, pdfPath);
		cairo_surface_destroy(s);
		out.commit();
	}
	if (!svgPath.empty()) {
		// In millimetre document units cairo writes the surface size as is,
		// so the surface is sized (and drawn) in millimetres.
		AtomicPath out(svgPath);
		cairo_surface_t *s =
		        cairo_svg_surface_create(out.tmp().c_str(), pageW * 1000, pageH * 1000);
		cairo_svg_surface_set_document_unit(s, CAIRO_SVG_UNIT_MM);
		drawTo(s, 1000, svgPath);
		cairo_surface_destroy(s);
		out.commit();
	}
	if (!pngPath.empty()) {
		AtomicPath out(pngPath);
		cairo_surface_t *s = cairo_image_surface_create(
		        CAIRO_FORMAT_RGB24, static_cast<int>(previewW), static_cast<int>(previewH));
		checkCairo(s, pngPath);
		cairo_t *cr = cairo_create(s);
		cairo_scale(cr, pxPerM, pxPerM);
		drawPage(cr, b, fam, pageW);
		cairo_destroy(cr);
		cairo_surface_flush(s);
		const cairo_status_t st = cairo_surface_write_to_png(s, out.tmp().c_str());
		cairo_surface_destroy(s);
		if (st != CAIRO_STATUS_SUCCESS)
			throw Error(pngPath + ": cannot write PNG (" + cairo_status_to_string(st) +
			            ")");
		out.commit();
	}
}

} // namespace doppel::calib
