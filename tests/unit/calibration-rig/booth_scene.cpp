#include "booth_scene.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <fcntl.h>
#include <stdexcept>
#include <sys/file.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace doppel::calib::test
{

namespace
{

constexpr const char *kVersion = "booth-scene v5";

double uni(std::mt19937_64 &g, double a, double b)
{
	// Not std::uniform_real_distribution: its output is not specified across
	// standard libraries, and fixtures must be the same everywhere.
	return a + (b - a) * (static_cast<double>(g() >> 11) / 9007199254740992.0);
}

Eigen::Matrix3d rotXYZ(double rx, double ry, double rz)
{
	return (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) *
	        Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
	        Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
	        .toRotationMatrix();
}

// Board pose facing direction `towards` (unit, world), rolled about its normal.
Pose boardFacing(const Eigen::Vector3d &centre, const Eigen::Vector3d &towards, double roll)
{
	const Eigen::Vector3d z = towards.normalized();
	Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z);
	if (x.norm() < 1e-6)
		x = Eigen::Vector3d::UnitX();
	x.normalize();
	const Eigen::Vector3d y = z.cross(x);
	Eigen::Matrix3d R;
	R.col(0) = x;
	R.col(1) = y;
	R.col(2) = z;
	Pose p;
	p.R = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
	p.t = centre;
	return p;
}

} // namespace

Pose lookAt(const Eigen::Vector3d &eye, const Eigen::Vector3d &target)
{
	const Eigen::Vector3d z = (target - eye).normalized();
	const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
	const Eigen::Vector3d y = z.cross(x);
	Pose p;
	p.R.row(0) = x;
	p.R.row(1) = y;
	p.R.row(2) = z;
	p.t = -p.R * eye;
	return p;
}

std::string fixtureRoot()
{
	return DOPPEL_CALIB_FIXTURE_DIR;
}

BoothScene makeBoothScene()
{
	BoothScene s;
	s.board = makeBoard({});
	std::mt19937_64 g(20261212);
	const double deg = M_PI / 180;
	struct CamSpec {
		double az, radius, height, fx, cxo, cyo, k1, k2, p1, p2, k3;
	};
	const CamSpec specs[3] = {
	        {0 * deg, 2.75, 2.25, 754.0, 2.1, -1.7, -0.118, 0.085, 0.0006, -0.0004, -0.015},
	        {56 * deg, 2.45, 2.05, 749.2, -3.4, 2.6, -0.131, 0.102, -0.0008, 0.0005, -0.028},
	        {-52 * deg, 2.95, 2.35, 758.7, 1.2, 3.3, -0.109, 0.071, 0.0004, 0.0009, -0.009},
	};
	for (const auto &c : specs) {
		CameraModel m;
		m.width = 640;
		m.height = 480;
		m.fx = c.fx;
		m.fy = c.fx * 1.0008;
		m.cx = 319.5 + c.cxo;
		m.cy = 239.5 + c.cyo;
		m.dist = {c.k1, c.k2, c.p1, c.p2, c.k3};
		s.cams.push_back(m);
		const Eigen::Vector3d eye(c.radius * std::sin(c.az), c.height,
		                          c.radius * std::cos(c.az));
		s.worldToCam.push_back(
		        lookAt(eye, {uni(g, -0.1, 0.1), uni(g, 0.85, 1.0), uni(g, -0.1, 0.1)}));
	}
	Pose worldFromBoard;
	worldFromBoard.R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
	worldFromBoard.t = {0, s.thickness, 0};
	// Frame 0: flat on the floor at the origin.
	s.floorFrame = 0;
	s.worldFromBoard.push_back(worldFromBoard);
	// 20 mid-booth views, each facing a point between two cameras so that
	// neighbouring cameras share it.
	std::vector<Eigen::Vector3d> eyes;
	for (const auto &p : s.worldToCam)
		eyes.push_back(p.inverse().t);
	for (int i = 0; i < 20; ++i) {
		const Eigen::Vector3d centre(uni(g, -0.35, 0.35), uni(g, 0.9, 1.6),
		                             uni(g, -0.35, 0.35));
		const int a = 0, b = 1 + i % 2;
		const double w = uni(g, 0.3, 0.7);
		Eigen::Vector3d dir = w * (eyes[a] - centre).normalized() +
		                      (1 - w) * (eyes[b] - centre).normalized();
		dir = rotXYZ(uni(g, -12, 12) * deg, uni(g, -12, 12) * deg, 0) * dir.normalized();
		s.worldFromBoard.push_back(boardFacing(centre, dir, uni(g, -35, 35) * deg));
	}
	// 6 close views per camera, aimed at the image corners and edges.
	// Board centre at these fractions of the half image, so that the board
	// reaches into each corner and along two edges.
	const double targets[6][2] = {{-0.6, -0.6}, {0.6, -0.6}, {-0.6, 0.6},
	                              {0.6, 0.6},   {0.0, 0.65}, {-0.65, 0.0}};
	for (size_t c = 0; c < s.cams.size(); ++c) {
		const Pose camFromWorld = s.worldToCam[c];
		const Pose worldFromCam = camFromWorld.inverse();
		for (int k = 0; k < 6; ++k) {
			const double d = uni(g, 0.9, 1.6);
			const CameraModel &m = s.cams[c];
			const Eigen::Vector3d pc(targets[k][0] * d * m.cx / m.fx,
			                         targets[k][1] * d * m.cy / m.fy, d);
			Pose boardInCam;
			boardInCam.R = rotXYZ(uni(g, -28, 28) * deg, uni(g, -28, 28) * deg,
			                      uni(g, -30, 30) * deg) *
			               Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())
			                       .toRotationMatrix();
			boardInCam.t = pc;
			s.worldFromBoard.push_back(worldFromCam * boardInCam);
		}
	}
	return s;
}

namespace {

// An exclusive flock on DIR.lock for the lifetime of the object: ctest runs
// test processes in parallel, and only one of them may check and (re)build
// a fixture at a time.
class FixtureLock {
public:
	explicit FixtureLock(const std::string &dir)
	{
		fs::create_directories(fs::path(dir).parent_path());
		fd_ = ::open((dir + ".lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
		if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0)
			throw std::runtime_error(dir + ".lock: cannot lock the test fixture");
	}
	~FixtureLock()
	{
		if (fd_ >= 0)
			::close(fd_); // releases the lock
	}
	FixtureLock(const FixtureLock &) = delete;
	FixtureLock &operator=(const FixtureLock &) = delete;

private:
	int fd_ = -1;
};

} // namespace

std::string renderBoothScene(const BoothScene &s, const std::string &dir)
{
	// Under the lock, a complete fixture of the current version is only ever
	// read; one of another version (a stale build folder) is replaced.
	FixtureLock lock(dir);
	const std::string manifest = dir + "/manifest.txt";
	{
		std::ifstream f(manifest);
		std::string line;
		if (f && std::getline(f, line) && line == kVersion)
			return dir;
	}
	// Render into a private folder and rename it into place, so that a
	// crashed run never leaves a half-written fixture behind.
	const std::string tmp = dir + ".tmp." + std::to_string(::getpid());
	fs::remove_all(tmp);
	const TagFamily fam(s.board.spec.family);
	for (size_t c = 0; c < s.cams.size(); ++c) {
		const std::string camDir = tmp + "/cam" + std::to_string(c);
		fs::create_directories(camDir);
		for (size_t f = 0; f < s.worldFromBoard.size(); ++f) {
			RenderParams rp;
			rp.seed = 1000 * c + f + 1;
			const cv::Mat img = renderBoardView(
			        s.board, fam, s.cams[c], s.worldToCam[c] * s.worldFromBoard[f], rp);
			char name[32];
			std::snprintf(name, sizeof name, "/%06zu.pgm", f);
			cv::imwrite(camDir + name, img);
		}
	}
	saveBoardJson(s.board, tmp + "/board.json");
	std::ofstream(tmp + "/manifest.txt")
	        << kVersion << "\n"
	        << "# Synthetic 3-camera booth (tests/unit/calibration-rig/booth_scene.cpp);"
	           " regenerated when the version line changes.\n";
	fs::remove_all(dir); // stale: not of the current version
	fs::rename(tmp, dir);
	return dir;
}

} // namespace doppel::calib::test
