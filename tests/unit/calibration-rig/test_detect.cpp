// Detection against rendered ground truth: ids, corner order, pixel-centre
// convention and sub-pixel accuracy.
#include "doppel/calib/detect.h"
#include "doppel/calib/synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace doppel::calib;

namespace
{

CameraModel testCamera()
{
	CameraModel c;
	c.width = 640;
	c.height = 480;
	c.fx = c.fy = 754.0;
	c.cx = 322.3;
	c.cy = 237.9;
	c.dist = {-0.12, 0.09, 0.0007, -0.0005, -0.02};
	return c;
}

// Board pose: board centre at `pos` (camera frame), rotated about x then y.
Pose boardPose(const Eigen::Vector3d &pos, double rxDeg, double ryDeg, double rzDeg)
{
	const double d = M_PI / 180;
	Pose p;
	// Board +z faces the camera: start from a 180 degree turn about x.
	p.R = (Eigen::AngleAxisd(rzDeg * d, Eigen::Vector3d::UnitZ()) *
	       Eigen::AngleAxisd(ryDeg * d, Eigen::Vector3d::UnitY()) *
	       Eigen::AngleAxisd(rxDeg * d, Eigen::Vector3d::UnitX()) *
	       Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
	              .toRotationMatrix();
	p.t = pos;
	return p;
}

struct ErrStats {
	double meanX = 0, meanY = 0, rms = 0, meanRadial = 0; // radial: + = outward from tag centre
	int n = 0;
};

ErrStats compare(const std::vector<TagDetection> &dets, const std::vector<TrueCorners> &truth,
                 bool raw)
{
	ErrStats s;
	for (const auto &t : truth)
		for (const auto &d : dets) {
			if (d.id != t.id)
				continue;
			const auto &c = raw ? d.rawCorners : d.corners;
			Eigen::Vector2d centre = 0.25 * (t.px[0] + t.px[1] + t.px[2] + t.px[3]);
			for (int k = 0; k < 4; ++k) {
				const Eigen::Vector2d e = c[k] - t.px[k];
				s.meanX += e.x();
				s.meanY += e.y();
				s.rms += e.squaredNorm();
				s.meanRadial += e.dot((t.px[k] - centre).normalized());
				++s.n;
			}
		}
	if (s.n) {
		s.meanX /= s.n;
		s.meanY /= s.n;
		s.meanRadial /= s.n;
		s.rms = std::sqrt(s.rms / s.n);
	}
	return s;
}

struct ViewCase {
	const char *legend;
	Eigen::Vector3d pos;
	double rx, ry, rz;
};

const ViewCase kViews[] = {
        {"frontal, 1.2 m", {0.0, 0.0, 1.2}, 0, 0, 0},
        {"tilted 35 deg about x, 1.5 m", {0.05, -0.02, 1.5}, 35, 0, 0},
        {"tilted 30 deg about y, rolled 20, 2.0 m", {-0.1, 0.05, 2.0}, 0, 30, 20},
        {"far, 3.0 m, compound tilt", {0.2, 0.1, 3.0}, 20, -25, -10},
        {"close, off-centre towards the image corner, 1.0 m", {0.25, 0.18, 1.0}, -15, 20, 5},
        {"rolled 90 deg, 1.8 m", {0.0, 0.0, 1.8}, 10, 10, 90},
};

} // namespace

TEST(CalibDetect, CornerOrderConventionAndAccuracy)
{
	const Board board = makeBoard({});
	const TagFamily fam(board.spec.family);
	const CameraModel cam = testCamera();
	Detector det(board.spec.family);
	double sumRawRadial = 0, sumRefRadial = 0;
	int views = 0;
	for (const auto &v : kViews) {
		SCOPED_TRACE(v.legend);
		const Pose pose = boardPose(v.pos, v.rx, v.ry, v.rz);
		RenderParams rp;
		rp.seed = 100 + views;
		const cv::Mat img = renderBoardView(board, fam, cam, pose, rp);
		const auto truth = trueCorners(board, cam, pose, 4.0);
		const auto dets = det.detect(img);
		ASSERT_FALSE(truth.empty());
		// Every fully visible tag is found, with its id.
		int found = 0;
		for (const auto &t : truth)
			for (const auto &d : dets)
				found += d.id == t.id;
		EXPECT_GE(found, static_cast<int>(truth.size()) - 1)
		        << "tags found " << found << " of " << truth.size();
		const ErrStats raw = compare(dets, truth, true), ref = compare(dets, truth, false);
		std::printf("%-52s n=%3d raw: mean (%+.3f,%+.3f) radial %+.3f rms %.3f | refined: "
		            "mean (%+.3f,%+.3f) radial %+.3f rms %.3f px\n",
		            v.legend, ref.n, raw.meanX, raw.meanY, raw.meanRadial, raw.rms,
		            ref.meanX, ref.meanY, ref.meanRadial, ref.rms);
		// Corner order and convention: a wrong order or a 0.5 px shift
		// would give errors of tens of pixels or >= 0.5 px.
		EXPECT_LT(raw.rms, 0.5);
		EXPECT_LT(ref.rms, 0.05);
		EXPECT_LT(ref.rms, 0.4 * raw.rms);
		EXPECT_LT(std::fabs(ref.meanX), 0.01);
		EXPECT_LT(std::fabs(ref.meanY), 0.01);
		EXPECT_LT(std::fabs(ref.meanRadial), 0.015);
		sumRawRadial += std::fabs(raw.meanRadial);
		sumRefRadial += std::fabs(ref.meanRadial);
		++views;
	}
	// Raw libapriltag corners are displaced along the tag diagonal (the
	// border is blurred into the quad fit); refinement removes most of it.
	EXPECT_GT(sumRawRadial / views, 0.025);
	EXPECT_LT(sumRefRadial / views, 0.006);
}
