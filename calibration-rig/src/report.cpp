#include "doppel/calib/report.h"

#include "doppel/calib/error.h"
#include "atomic_path.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace doppel::calib
{

namespace
{

constexpr int kGridX = 16, kGridY = 12;

std::vector<int> coverageGrid(const CameraResult &c)
{
	std::vector<int> g(kGridX * kGridY, 0);
	for (const auto &r : c.residuals) {
		if (r.outlier)
			continue;
		const int gx = std::clamp(static_cast<int>(r.px.x() / c.model.width * kGridX), 0,
		                          kGridX - 1);
		const int gy = std::clamp(static_cast<int>(r.px.y() / c.model.height * kGridY), 0,
		                          kGridY - 1);
		++g[gy * kGridX + gx];
	}
	return g;
}

std::string fmt(double v, int prec)
{
	std::ostringstream s;
	s.setf(std::ios::fixed);
	s.precision(prec);
	s << v;
	return s.str();
}

void writePng(const std::string &path, const cv::Mat &img)
{
	bool ok = false;
	try {
		ok = cv::imwrite(path, img);
	} catch (const cv::Exception &) {
		ok = false;
	}
	if (!ok)
		throw Error(path + ": cannot write PNG");
}

cv::Mat coverageImage(const CameraResult &c)
{
	const auto g = coverageGrid(c);
	const int peak = std::max(1, *std::max_element(g.begin(), g.end()));
	cv::Mat cells(kGridY, kGridX, CV_8U);
	for (int y = 0; y < kGridY; ++y)
		for (int x = 0; x < kGridX; ++x)
			cells.at<uint8_t>(y, x) =
			        static_cast<uint8_t>(255.0 * g[y * kGridX + x] / peak);
	cv::Mat big, colour;
	cv::resize(cells, big, cv::Size(c.model.width, c.model.height), 0, 0, cv::INTER_NEAREST);
	cv::applyColorMap(big, colour, cv::COLORMAP_VIRIDIS);
	for (int y = 0; y < kGridY; ++y)
		for (int x = 0; x < kGridX; ++x)
			if (g[y * kGridX + x] == 0) {
				const cv::Rect r(x * c.model.width / kGridX,
				                 y * c.model.height / kGridY,
				                 c.model.width / kGridX, c.model.height / kGridY);
				colour(r).setTo(cv::Scalar(40, 40, 40));
				cv::line(colour, r.tl(), r.br(), cv::Scalar(0, 0, 200), 1);
			}
	for (const auto &r : c.residuals)
		if (!r.outlier)
			cv::circle(colour, cv::Point(cvRound(r.px.x()), cvRound(r.px.y())), 1,
			           cv::Scalar(255, 255, 255), -1);
	cv::putText(colour,
	            "cam" + std::to_string(c.id) + " coverage " +
	                    fmt(100 * coverageFraction(c), 0) + "% of cells (dark = no corner)",
	            cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
	            cv::LINE_AA);
	return colour;
}

cv::Mat residualImage(const CameraResult &c, double *scaleOut)
{
	cv::Mat img(c.model.height, c.model.width, CV_8UC3, cv::Scalar(255, 255, 255));
	// Magnify so that the median residual is ~8 px long.
	const double scale = c.median > 0 ? std::clamp(8.0 / c.median, 1.0, 1000.0) : 100.0;
	*scaleOut = scale;
	for (const auto &r : c.residuals) {
		const cv::Point2d a(r.px.x(), r.px.y());
		const cv::Point2d b = a + cv::Point2d(r.r.x() * scale, r.r.y() * scale);
		if (r.outlier)
			cv::circle(img, a, 4, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
		cv::line(img, a, b, r.outlier ? cv::Scalar(0, 0, 255) : cv::Scalar(160, 60, 0), 1,
		         cv::LINE_AA);
	}
	cv::putText(img,
	            "cam" + std::to_string(c.id) + " residuals x" + fmt(scale, 0) + "  rms " +
	                    fmt(c.rms, 3) + " px  max " + fmt(c.max, 3) + " px  outliers (red) " +
	                    std::to_string(c.outliers),
	            cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
	            cv::LINE_AA);
	return img;
}

std::string htmlEscape(const std::string &s)
{
	std::string o;
	for (char ch : s) {
		switch (ch) {
		case '<':
			o += "&lt;";
			break;
		case '>':
			o += "&gt;";
			break;
		case '&':
			o += "&amp;";
			break;
		case '"':
			o += "&quot;";
			break;
		default:
			o += ch;
		}
	}
	return o;
}

} // namespace

double coverageFraction(const CameraResult &c)
{
	const auto g = coverageGrid(c);
	return static_cast<double>(std::count_if(g.begin(), g.end(), [](int n) { return n > 0; })) /
	       g.size();
}

void writeReport(const SolveResult &r, const ReportInfo &info, const std::string &outDir)
{
	std::error_code ec;
	fs::create_directories(outDir, ec);
	if (!fs::is_directory(outDir))
		throw Error(outDir + ": cannot create report folder");
	nlohmann::json j;
	j["format"] = "doppel-calibration-report";
	j["version"] = 1;
	j["board"] = info.boardPath;
	j["frames"] = info.framesDir;
	j["calibration"] = info.calibrationPath;
	j["floor_view"] = r.floorView;
	j["board_thickness_m"] = r.boardThickness;
	j["frames_used"] = r.framesUsed;
	j["views_dropped_too_few_tags"] = r.viewsDropped;
	j["outliers"] = r.totalOutliers;
	j["intrinsics_refined"] = r.intrinsicsRefined;
	std::ostringstream rows, worst;
	for (const auto &c : r.cameras) {
		const std::string cov = "cam" + std::to_string(c.id) + "_coverage.png";
		const std::string res = "cam" + std::to_string(c.id) + "_residuals.png";
		writePng(outDir + "/" + cov, coverageImage(c));
		double scale = 1;
		writePng(outDir + "/" + res, residualImage(c, &scale));
		j["cameras"].push_back({{"id", c.id},
		                        {"rms_px", c.rms},
		                        {"median_px", c.median},
		                        {"max_px", c.max},
		                        {"corners", c.observations},
		                        {"views", c.views},
		                        {"outliers", c.outliers},
		                        {"initial_rms_px", c.initialRms},
		                        {"coverage", coverageFraction(c)},
		                        {"fx", c.model.fx},
		                        {"fy", c.model.fy},
		                        {"cx", c.model.cx},
		                        {"cy", c.model.cy},
		                        {"sigma",
		                         {{"fx_px", c.sigmaFx},
		                          {"fy_px", c.sigmaFy},
		                          {"cx_px", c.sigmaCx},
		                          {"cy_px", c.sigmaCy},
		                          {"pos_mm", c.sigmaPosMm},
		                          {"rot_deg", c.sigmaRotDeg}}},
		                        {"coverage_png", cov},
		                        {"residuals_png", res}});
		rows << "<tr><td>cam" << c.id << "</td><td>" << c.views << "</td><td>"
		     << c.observations << "</td><td>" << fmt(c.rms, 3) << "</td><td>"
		     << fmt(c.median, 3) << "</td><td>" << fmt(c.max, 3) << "</td><td>"
		     << c.outliers << "</td><td>" << fmt(100 * coverageFraction(c), 0)
		     << "%</td><td>" << fmt(c.model.fx, 2) << " &plusmn; " << fmt(c.sigmaFx, 2)
		     << "</td><td>(" << fmt(c.model.cx, 2) << ", " << fmt(c.model.cy, 2)
		     << ") &plusmn; (" << fmt(c.sigmaCx, 2) << ", " << fmt(c.sigmaCy, 2)
		     << ")</td><td>"
		     << (c.id == r.referenceCamera
		                 ? std::string("reference")
		                 : fmt(c.sigmaPosMm, 2) + " mm, " + fmt(c.sigmaRotDeg, 3) + "&deg;")
		     << "</td></tr>\n";
	}
	for (const auto &w : r.worstViews) {
		j["worst_views"].push_back({{"cam", w.cam},
		                            {"frame", w.frame},
		                            {"corners", w.corners},
		                            {"rms_px", w.rms}});
		worst << "<tr><td>cam" << w.cam << "</td><td>" << w.frame << "</td><td>"
		      << w.corners << "</td><td>" << fmt(w.rms, 3) << "</td></tr>\n";
	}
	writeTextAtomically(outDir + "/report.json", j.dump(2) + "\n");
	std::ostringstream h;
	h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>Doppel calibration "
	     "report</title>\n"
	     "<style>body{font-family:sans-serif;margin:1.5em;max-width:1400px}table{border-"
	     "collapse:collapse;margin:.5em 0}"
	     "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}"
	     "img{width:320px;margin:2px;border:1px solid "
	     "#ccc}.cams{display:flex;flex-wrap:wrap}</style></head><body>\n"
	  << "<h1>Doppel calibration report</h1>\n<p>Board <code>" << htmlEscape(info.boardPath)
	  << "</code>, frames <code>" << htmlEscape(info.framesDir) << "</code>, output <code>"
	  << htmlEscape(info.calibrationPath) << "</code>. " << r.framesUsed
	  << " frame groups used, " << r.viewsDropped << " views dropped (too few tags), "
	  << r.totalOutliers << " outlier corners rejected. Intrinsics "
	  << (r.intrinsicsRefined ? "refined jointly" : "held fixed")
	  << ". World frame: floor view " << r.floorView << ", board thickness "
	  << fmt(r.boardThickness * 1000, 1)
	  << " mm, +Y up, origin at the board origin on the floor.</p>\n"
	  << "<h2>Cameras</h2><table><tr><th>camera</th><th>views</th><th>corners</th><th>RMS "
	     "px</th><th>median px</th>"
	     "<th>max px</th><th>outliers</th><th>coverage</th><th>fx &plusmn; "
	     "1&sigma;</th><th>(cx, cy) &plusmn; 1&sigma;</th>"
	     "<th>pose 1&sigma; vs reference</th></tr>\n"
	  << rows.str() << "</table>\n"
	  << "<p>Uncertainties are predicted from the bundle-adjustment covariance scaled by the "
	     "residual variance.</p>\n"
	  << "<h2>Worst views</h2><table><tr><th>camera</th><th>frame</th><th>corners</th><th>RMS "
	     "px</th></tr>\n"
	  << worst.str() << "</table>\n<h2>Coverage and residuals</h2>\n";
	for (const auto &c : r.cameras)
		h << "<div class=\"cams\"><img src=\"cam" << c.id << "_coverage.png\" alt=\"cam"
		  << c.id << " coverage\"><img src=\"cam" << c.id << "_residuals.png\" alt=\"cam"
		  << c.id << " residuals\"></div>\n";
	h << "</body></html>\n";
	writeTextAtomically(outDir + "/report.html", h.str());
}

} // namespace doppel::calib
