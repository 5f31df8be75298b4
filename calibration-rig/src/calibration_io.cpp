#include "doppel/calib/calibration_io.h"

#include "doppel/calib/error.h"
#include "doppel/calib_check.h"
#include "atomic_path.hpp"
#include "strict_json.hpp"

#include <Eigen/Dense>
#include <fstream>
#include <nlohmann/json.hpp>

namespace doppel::calib
{

using nlohmann::json;

void saveCalibrationJson(const SolveResult &r, const CalibrationMeta &meta, const std::string &path)
{
	json j;
	j["format"] = "doppel-calibration";
	j["version"] = 1;
	j["cameras"] = json::array();
	for (const auto &c : r.cameras) {
		const CameraModel &m = c.model;
		json jc;
		jc["id"] = c.id;
		jc["serial"] = meta.serials.count(c.id) ? meta.serials.at(c.id) : "";
		jc["width"] = m.width;
		jc["height"] = m.height;
		jc["K"] = {m.fx, 0.0, m.cx, 0.0, m.fy, m.cy, 0.0, 0.0, 1.0};
		jc["dist"] = {m.dist[0], m.dist[1], m.dist[2], m.dist[3], m.dist[4]};
		for (int i = 0; i < 3; ++i)
			for (int k = 0; k < 3; ++k)
				jc["R"].push_back(c.worldToCam.R(i, k));
		jc["t"] = {c.worldToCam.t.x(), c.worldToCam.t.y(), c.worldToCam.t.z()};
		jc["rms_px"] = c.rms;
		jc["median_px"] = c.median;
		jc["max_px"] = c.max;
		jc["corners"] = c.observations;
		jc["outliers"] = c.outliers;
		jc["sigma"] = {{"fx_px", c.sigmaFx},     {"fy_px", c.sigmaFy},
		               {"cx_px", c.sigmaCx},     {"cy_px", c.sigmaCy},
		               {"pos_mm", c.sigmaPosMm}, {"rot_deg", c.sigmaRotDeg}};
		j["cameras"].push_back(jc);
	}
	j["world"] = {{"up", "+y"},
	              {"board", meta.board},
	              {"floor_view", r.floorView},
	              {"board_thickness_m", r.boardThickness}};
	j["solver"] = {{"reference_camera", r.referenceCamera},
	               {"frames", r.framesUsed},
	               {"intrinsics_refined", r.intrinsicsRefined},
	               {"outliers", r.totalOutliers},
	               {"model", "opencv pinhole + k1,k2,p1,p2,k3; pixel centres at integers"}};
	writeTextAtomically(path, j.dump(2) + "\n");
}

namespace
{

std::string readText(const std::string &path)
{
	std::ifstream f(path);
	if (!f)
		throw Error(path + ": cannot open");
	return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

json parseJson(const std::string &text, const std::string &path)
{
	return parseStrictJson(text, path);
}

std::vector<double> numbers(const json &j, const std::string &where, size_t n)
{
	if (!j.is_array() || j.size() != n)
		throw Error(where + ": expected an array of " + std::to_string(n) + " numbers");
	std::vector<double> v;
	for (const auto &x : j) {
		if (!x.is_number() || !std::isfinite(x.get<double>()))
			throw Error(where + ": expected an array of " + std::to_string(n) +
			            " finite numbers");
		v.push_back(x.get<double>());
	}
	return v;
}

const json &field(const json &o, const char *key, const std::string &where)
{
	if (!o.is_object() || !o.contains(key))
		throw Error(where + "." + key + ": missing");
	return o[key];
}

CameraModel parseModel(const json &jc, const std::string &where)
{
	CameraModel m;
	const json &w = field(jc, "width", where), &h = field(jc, "height", where);
	if (!w.is_number_integer() || w.get<int64_t>() < 1 || w.get<int64_t>() > 16384)
		throw Error(where + ".width: expected an integer 1..16384");
	if (!h.is_number_integer() || h.get<int64_t>() < 1 || h.get<int64_t>() > 16384)
		throw Error(where + ".height: expected an integer 1..16384");
	m.width = static_cast<int>(w.get<int64_t>());
	m.height = static_cast<int>(h.get<int64_t>());
	const auto K = numbers(field(jc, "K", where), where + ".K", 9);
	if (K[1] != 0 || K[3] != 0 || K[6] != 0 || K[7] != 0 || K[8] != 1)
		throw Error(where + ".K: expected [fx,0,cx, 0,fy,cy, 0,0,1]");
	if (!(K[0] > 0 && K[4] > 0))
		throw Error(where + ".K: fx and fy must be > 0");
	m.fx = K[0];
	m.cx = K[2];
	m.fy = K[4];
	m.cy = K[5];
	const auto d = numbers(field(jc, "dist", where), where + ".dist", 5);
	for (int i = 0; i < 5; ++i)
		m.dist[i] = d[i];
	return m;
}

} // namespace

std::vector<CameraResult> loadCalibrationJson(const std::string &path)
{
	return parseCalibrationJson(readText(path), path);
}

std::vector<CameraResult> parseCalibrationJson(const std::string &text, const std::string &path)
{
	const json j = parseJson(text, path);
	if (!j.is_object() || !j.contains("format") || j["format"] != "doppel-calibration")
		throw Error(path + ": format: expected \"doppel-calibration\"");
	if (!j.contains("version") || j["version"] != 1)
		throw Error(path + ": version: expected 1");
	const json &cams = field(j, "cameras", path);
	if (!cams.is_array() || cams.empty())
		throw Error(path + ": cameras: expected a non-empty array");
	std::vector<CameraResult> out;
	for (size_t i = 0; i < cams.size(); ++i) {
		const std::string where = path + ": cameras[" + std::to_string(i) + "]";
		CameraResult c;
		const json &id = field(cams[i], "id", where);
		if (!id.is_number_integer() || id.get<int64_t>() < 0 || id.get<int64_t>() > 1000000)
			throw Error(where + ".id: expected an integer 0..1000000");
		c.id = static_cast<int>(id.get<int64_t>());
		for (const auto &o : out)
			if (o.id == c.id)
				throw Error(where + ".id: duplicate camera id " +
				            std::to_string(c.id));
		c.model = parseModel(cams[i], where);
		const auto R = numbers(field(cams[i], "R", where), where + ".R", 9);
		const auto t = numbers(field(cams[i], "t", where), where + ".t", 3);
		for (int r = 0; r < 3; ++r) {
			for (int k = 0; k < 3; ++k)
				c.worldToCam.R(r, k) = R[3 * r + k];
			c.worldToCam.t[r] = t[r];
		}
		const double orth =
		        (c.worldToCam.R * c.worldToCam.R.transpose() - Eigen::Matrix3d::Identity())
		                .norm();
		if (orth > 1e-6 || c.worldToCam.R.determinant() < 0)
			throw Error(where + ".R: not a rotation matrix (orthonormal, det +1)");
		// The plausibility check shared with the box's reader (common/).
		doppel_camera_params p{};
		p.width = c.model.width;
		p.height = c.model.height;
		const double K[9] = {c.model.fx, 0, c.model.cx, 0, c.model.fy, c.model.cy, 0, 0, 1};
		std::copy(K, K + 9, p.K);
		std::copy(c.model.dist.begin(), c.model.dist.end(), p.dist);
		std::copy(R.begin(), R.end(), p.R);
		std::copy(t.begin(), t.end(), p.t);
		const char *fieldName = "";
		char why[200];
		if (doppel_camera_check(&p, &fieldName, why, sizeof why))
			throw Error(where + "." + fieldName + ": " + why);
		if (cams[i].contains("rms_px") && cams[i]["rms_px"].is_number())
			c.rms = cams[i]["rms_px"].get<double>();
		out.push_back(c);
	}
	return out;
}

CameraModel loadLensPreset(const std::string &path)
{
	const json j = parseJson(readText(path), path);
	if (j.is_object() && j.contains("cameras")) {
		if (!j["cameras"].is_array() || j["cameras"].empty())
			throw Error(path + ": cameras: expected a non-empty array");
		return parseModel(j["cameras"][0], path + ": cameras[0]");
	}
	return parseModel(j, path);
}

} // namespace doppel::calib
