#include "physics/ragdoll.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include "physics/collision.hpp"

namespace doppel::physics {

using model::kSegmentCount;
using model::Mat3;
using model::Quat;

namespace {

constexpr double kStepRate = 1200.0; // physics steps per second
constexpr double kGravity = 9.81;
constexpr double kRefMass = 70.0, kRefStature = 1.70;

// Stature implied by a skeleton: feet to the top of the head, neutral pose
// (as model::collisionCapsules estimates it).
double statureOf(const model::Skeleton &s)
{
	double legs = -(s.offset[model::kLThigh].y + s.offset[model::kLShin].y +
			s.offset[model::kLFoot].y + s.offset[model::kLToe].y);
	double torso = s.offset[model::kChest].y + s.offset[model::kHead].y + s.tip[model::kHead].y;
	return legs + torso;
}

std::vector<Hinge> buildHinges()
{
	std::vector<Hinge> h;
	const Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
	auto add = [&](int seg, char axisName, const Vec3 &axis, double lo, double hi, double kp,
		       double kd, double torque) {
		h.push_back({std::string(model::segmentName(seg)) + "_" + axisName, seg, axis, lo, hi, kp, kd,
			     torque});
	};
	// Trunk and head: flexion (x), lateral bend (z), twist (y).
	add(model::kAbdomen, 'x', X, -0.4, 0.9, 400, 30, 300);
	add(model::kAbdomen, 'z', Z, -0.4, 0.4, 400, 30, 300);
	add(model::kAbdomen, 'y', Y, -0.5, 0.5, 500, 40, 200);
	add(model::kChest, 'x', X, -0.3, 0.5, 300, 20, 250);
	add(model::kChest, 'z', Z, -0.3, 0.3, 300, 20, 250);
	add(model::kChest, 'y', Y, -0.4, 0.4, 400, 30, 150);
	add(model::kHead, 'x', X, -0.6, 0.8, 60, 5, 40);
	add(model::kHead, 'z', Z, -0.5, 0.5, 60, 5, 40);
	add(model::kHead, 'y', Y, -1.0, 1.0, 40, 4, 30);
	// Limbs, left side; the right side mirrors (y and z ranges negated).
	struct LimbHinge {
		int seg;
		char axisName;
		Vec3 axis;
		double lo, hi, kp, kd, torque;
	};
	const LimbHinge left[] = {
		{model::kLUpperArm, 'z', Z, -1.55, 1.3, 60, 5, 80},  // raise (+) / lower (-)
		{model::kLUpperArm, 'y', Y, -1.3, 0.8, 60, 5, 80},   // forward (-) / back (+)
		{model::kLUpperArm, 'x', X, -1.2, 1.2, 30, 3, 40},   // twist
		{model::kLForearm, 'y', Y, -2.5, 0.0, 30, 2.5, 50},  // elbow flexion (-)
		{model::kLHand, 'z', Z, -1.0, 1.0, 5, 0.4, 10},
		{model::kLHand, 'y', Y, -0.5, 0.5, 5, 0.4, 10},
		{model::kLThigh, 'x', X, -2.0, 0.5, 2000, 80, 300},  // flexion (-) / extension (+)
		{model::kLThigh, 'z', Z, -0.4, 0.8, 1000, 60, 300},  // abduction (+)
		{model::kLThigh, 'y', Y, -0.6, 0.6, 300, 20, 100},   // twist
		{model::kLShin, 'x', X, -0.02, 2.5, 2000, 80, 300},  // knee flexion (+)
		{model::kLFoot, 'x', X, -0.8, 0.7, 1500, 60, 200},    // plantar (+) / dorsiflexion (-)
		{model::kLFoot, 'z', Z, -0.4, 0.4, 400, 20, 150},    // inversion / eversion
	};
	for (int side = 0; side < 2; ++side) {
		for (const LimbHinge &l : left) {
			if (l.seg >= model::kLThigh) // legs after both arms
				continue;
			int seg = side ? l.seg + 4 : l.seg;
			bool flip = side && l.axisName != 'x';
			add(seg, l.axisName, l.axis, flip ? -l.hi : l.lo, flip ? -l.lo : l.hi, l.kp, l.kd, l.torque);
		}
	}
	for (int side = 0; side < 2; ++side) {
		for (const LimbHinge &l : left) {
			if (l.seg < model::kLThigh)
				continue;
			int seg = side ? l.seg + 4 : l.seg;
			bool flip = side && l.axisName != 'x';
			add(seg, l.axisName, l.axis, flip ? -l.hi : l.lo, flip ? -l.lo : l.hi, l.kp, l.kd, l.torque);
		}
	}
	return h;
}

// Geometry of the foot boxes in the foot frame.
struct FootBox {
	Vec3 centre, half;
};
FootBox footBox(const model::Skeleton &s, int foot)
{
	const double H = statureOf(s);
	const int toe = foot + 1;
	const double toeTip = s.offset[toe].z + s.tip[toe].z;
	const double heel = -toeTip / 3.0; // the ankle a quarter of the foot length from the heel
	const double sole = -0.039 * H;    // Winter's ankle height
	const double height = 0.035 * H / kRefStature;
	const double width = 0.055 * H;
	const double x = 0.5 * (s.offset[toe].x + s.tip[toe].x);
	return {{x, sole + 0.5 * height, 0.5 * (heel + toeTip)}, {0.5 * width, 0.5 * height, 0.5 * (toeTip - heel)}};
}

std::string num(double v)
{
	std::ostringstream o;
	o << std::setprecision(9) << v;
	return o.str();
}
std::string vec(const Vec3 &v) { return num(v.x) + " " + num(v.y) + " " + num(v.z); }

// Standing target of every hinge (before jitter).
double stanceTarget(const Hinge &h)
{
	constexpr double kKnee = 0.08;
	const std::string &n = h.name;
	if (n == "lupperarm_z") return -1.25;
	if (n == "rupperarm_z") return 1.25;
	if (n == "lupperarm_y") return -0.12;
	if (n == "rupperarm_y") return 0.12;
	if (n == "lforearm_y") return -0.3;
	if (n == "rforearm_y") return 0.3;
	if (n == "lthigh_x" || n == "rthigh_x") return -kKnee;
	if (n == "lshin_x" || n == "rshin_x") return 2.0 * kKnee;
	if (n == "lfoot_x" || n == "rfoot_x") return -kKnee;
	return 0.0;
}

// MuJoCo reports errors through a callback that must not return.
[[noreturn]] void mujocoError(const char *msg) { throw std::runtime_error(std::string("mujoco: ") + msg); }
thread_local std::string gWarning;
void mujocoWarning(const char *msg) { gWarning = msg; }

struct ModelDeleter {
	void operator()(mjModel *m) const { mj_deleteModel(m); }
};
struct DataDeleter {
	void operator()(mjData *d) const { mj_deleteData(d); }
};

std::unique_ptr<mjModel, ModelDeleter> compile(const std::string &xml)
{
	mju_user_error = mujocoError;
	mju_user_warning = mujocoWarning;
	auto vfs = std::make_unique<mjVFS>();
	mj_defaultVFS(vfs.get());
	const char *name = "doppel_ragdoll.xml";
	if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
		throw std::runtime_error("mujoco: cannot create the in-memory model file");
	int idx = mj_findFileVFS(vfs.get(), name);
	std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
	char err[1000] = "";
	mjModel *m = mj_loadXML(name, vfs.get(), err, sizeof err);
	mj_deleteVFS(vfs.get());
	if (!m)
		throw std::runtime_error(std::string("mujoco: ragdoll model rejected: ") + err);
	return std::unique_ptr<mjModel, ModelDeleter>(m);
}

Quat toQuat(const mjtNum *q) { return glm::normalize(Quat(q[0], q[1], q[2], q[3])); }
Vec3 toVec(const mjtNum *v) { return Vec3(v[0], v[1], v[2]); }
Mat3 toMat(const mjtNum *m)
{
	// MuJoCo: row-major 3x3; glm: column-major.
	Mat3 r;
	for (int row = 0; row < 3; ++row)
		for (int col = 0; col < 3; ++col)
			r[col][row] = m[3 * row + col];
	return r;
}

// 2D convex hull (x, z) by the monotone chain; returns counter-clockwise
// vertices.
using P2 = std::array<double, 2>;
std::vector<P2> convexHull(std::vector<P2> p)
{
	std::sort(p.begin(), p.end());
	p.erase(std::unique(p.begin(), p.end()), p.end());
	if (p.size() < 3)
		return p;
	auto cross = [](const P2 &o, const P2 &a, const P2 &b) {
		return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
	};
	std::vector<P2> h(2 * p.size());
	size_t k = 0;
	for (size_t i = 0; i < p.size(); ++i) {
		while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0)
			--k;
		h[k++] = p[i];
	}
	for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
		while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0)
			--k;
		h[k++] = p[i - 1];
	}
	h.resize(k - 1);
	return h;
}

// Signed distance of q outside the convex polygon (negative inside).
double outsideDistance(const std::vector<P2> &poly, const P2 &q)
{
	if (poly.empty())
		return 1e9;
	auto segDist = [](const P2 &a, const P2 &b, const P2 &q) {
		double dx = b[0] - a[0], dz = b[1] - a[1];
		double l2 = dx * dx + dz * dz;
		double t = l2 > 0 ? std::clamp(((q[0] - a[0]) * dx + (q[1] - a[1]) * dz) / l2, 0.0, 1.0) : 0.0;
		double ex = a[0] + t * dx - q[0], ez = a[1] + t * dz - q[1];
		return std::sqrt(ex * ex + ez * ez);
	};
	double best = 1e9;
	bool inside = poly.size() >= 3;
	for (size_t i = 0; i < poly.size(); ++i) {
		const P2 &a = poly[i], &b = poly[(i + 1) % poly.size()];
		best = std::min(best, segDist(a, b, q));
		if (poly.size() >= 3) {
			double c = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
			if (c < 0)
				inside = false;
		}
	}
	return inside ? -best : best;
}

double wrapPi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The simulation: model, data, indices and controller state.
class Sim {
public:
	Sim(const model::Skeleton &skel, const ReactionOptions &opt)
	    : skel_(skel), opt_(opt), rng_(opt.seed)
	{
		stature_ = statureOf(skel);
		model_ = compile(ragdollMjcf(skel));
		data_.reset(mj_makeData(model_.get()));
		const auto &hs = hinges();
		for (const Hinge &h : hs) {
			int j = mj_name2id(model_.get(), mjOBJ_JOINT, h.name.c_str());
			int a = mj_name2id(model_.get(), mjOBJ_ACTUATOR, h.name.c_str());
			if (j < 0 || a < 0)
				throw std::runtime_error("ragdoll: joint or actuator missing: " + h.name);
			qadr_.push_back(model_->jnt_qposadr[j]);
			dadr_.push_back(model_->jnt_dofadr[j]);
			act_.push_back(a);
			// +-1 degree of stance jitter per hinge, from the seed.
			double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
			stance_.push_back(std::clamp(stanceTarget(h) + (2.0 * u - 1.0) * M_PI / 180.0, h.lo, h.hi));
			kp_.push_back(model_->actuator_gainprm[a * mjNGAIN]);
			kd_.push_back(model_->dof_damping[model_->jnt_dofadr[j]]);
			force_.push_back(model_->actuator_forcerange[2 * a + 1]);
		}
		for (int s = 0; s < kSegmentCount; ++s)
			body_[s] = mj_name2id(model_.get(), mjOBJ_BODY, std::string(model::segmentName(s)).c_str());
		floorGeom_ = mj_name2id(model_.get(), mjOBJ_GEOM, "floor");
		footGeom_[0] = mj_name2id(model_.get(), mjOBJ_GEOM, "lfoot_sole");
		footGeom_[1] = mj_name2id(model_.get(), mjOBJ_GEOM, "rfoot_sole");
		box_[0] = footBox(skel, model::kLFoot);
		box_[1] = footBox(skel, model::kRFoot);
		thigh_ = glm::length(skel.offset[model::kLShin]);
		shin_ = glm::length(skel.offset[model::kLFoot]);
		// Standing: the stance posture with the soles on the floor.
		mjData *d = data_.get();
		for (size_t i = 0; i < hs.size(); ++i) {
			d->qpos[qadr_[i]] = stance_[i];
			d->ctrl[act_[i]] = stance_[i];
		}
		d->qpos[0] = d->qpos[2] = 0.0;
		d->qpos[1] = 0.0;
		d->qpos[3] = 1.0;
		d->qpos[4] = d->qpos[5] = d->qpos[6] = 0.0;
		mj_kinematics(model_.get(), d);
		double lowest = 1e9;
		for (int f = 0; f < 2; ++f)
			for (const Vec3 &c : soleCorners(f))
				lowest = std::min(lowest, c.y);
		d->qpos[1] = -lowest + 0.001;
		mj_forward(model_.get(), d);
		standHeight_ = d->xpos[3 * body_[model::kPelvis] + 1];
		legLength_ = standHeight_; // pelvis above the floor: the pendulum length of the XcoM
		prevCom_ = com();
	}

	// Simulate, recording from settleTime on.
	ReactionClip run(const Push &push)
	{
		const double dt = 1.0 / kStepRate;
		const int perFrame = static_cast<int>(std::lround(kStepRate / opt_.frameRate));
		const double tRecord = opt_.settleTime;
		const double tImpact = tRecord + opt_.preImpact;
		const double tEnd = tRecord + opt_.maxDuration;
		const double force = push.impulse / push.duration;
		ReactionClip clip;
		clip.frameTime = perFrame / kStepRate;
		clip.keytimes.impact = opt_.preImpact;
		mjModel *m = model_.get();
		mjData *d = data_.get();
		Vec3 origin(0.0);
		std::array<Vec3, 2> footStart{};
		double lastMoving = 0.0;
		const int pushBody = body_[push.segment];
		for (long step = 0;; ++step) {
			const double t = step * dt;
			mj_step1(m, d);
			checkFinite(t);
			if (t >= tRecord && (step - static_cast<long>(std::lround(tRecord * kStepRate))) % perFrame == 0) {
				if (clip.frames.empty()) {
					origin = Vec3(d->xpos[3 * body_[0]], 0.0, d->xpos[3 * body_[0] + 2]);
					clip.standingPelvisHeight = d->xpos[3 * body_[0] + 1];
					for (int f = 0; f < 2; ++f)
						footStart[f] = toVec(d->xpos + 3 * body_[model::kLFoot + 4 * f]);
				}
				record(clip, origin);
				const Vec3 c = clip.com.back();
				if (clip.com.size() >= 2 && t > tImpact) {
					double speed = glm::length(c - clip.com[clip.com.size() - 2]) / clip.frameTime;
					if (speed >= 0.1)
						lastMoving = t - tRecord;
				}
				const double clipT = t - tRecord;
				const bool pushOver = t > tImpact + push.duration + 0.3;
				if (clipT >= opt_.maxDuration - 1e-9 ||
				    (pushOver && clipT - lastMoving >= opt_.tailAfterSettled && clipT > opt_.preImpact + 0.8))
					break;
			}
			if (t > tEnd + 1.0)
				break;
			control(t, t >= tImpact, t >= tImpact + opt_.reflexDelay, t - tRecord);
			for (int i = 0; i < 6; ++i)
				d->xfrc_applied[6 * pushBody + i] = 0.0;
			if (t >= tImpact && t < tImpact + push.duration)
				for (int i = 0; i < 3; ++i)
					d->xfrc_applied[6 * pushBody + i] = force * push.direction[i];
			groundCheck(t - tRecord, clip, t >= tRecord);
			mj_step2(m, d);
		}
		clip.steps = steps_;
		clip.keytimes.step = firstStep_;
		clip.keytimes.settled = std::min(lastMoving, clip.frameTime * (clip.frames.size() - 1));
		if (clip.keytimes.settled < clip.keytimes.impact)
			clip.keytimes.settled = clip.keytimes.impact;
		bool moved = false;
		for (int f = 0; f < 2; ++f) {
			Vec3 now = toVec(d->xpos + 3 * body_[model::kLFoot + 4 * f]);
			Vec3 delta = now - footStart[f];
			if (std::hypot(delta.x, delta.z) > 0.05)
				moved = true;
		}
		clip.keytimes.ground = ground_;
		clip.outcome = ground_ ? Outcome::Fall : (steps_ > 0 || moved) ? Outcome::Step : Outcome::Recover;
		return clip;
	}

private:
	Vec3 com() const { return toVec(data_->subtree_com + 3 * body_[model::kPelvis]); }

	std::array<Vec3, 4> soleCorners(int foot) const
	{
		const int b = body_[model::kLFoot + 4 * foot];
		const Vec3 p = toVec(data_->xpos + 3 * b);
		const Mat3 R = toMat(data_->xmat + 9 * b);
		const FootBox &fb = box_[foot];
		std::array<Vec3, 4> out;
		int k = 0;
		for (int sx = -1; sx <= 1; sx += 2)
			for (int sz = -1; sz <= 1; sz += 2)
				out[k++] = p + R * (fb.centre + Vec3(sx * fb.half.x, -fb.half.y, sz * fb.half.z));
		return out;
	}

	void checkFinite(double t) const
	{
		const mjData *d = data_.get();
		for (int i = 0; i < model_->nq; ++i)
			if (!std::isfinite(d->qpos[i]))
				throw std::runtime_error("ragdoll: non-finite state at t = " + num(t) + " s");
		for (int i = 0; i < mjNWARNING; ++i)
			if (d->warning[i].number > 0)
				throw std::runtime_error("ragdoll: unstable at t = " + num(t) + " s: " + gWarning);
	}

	void record(ReactionClip &clip, const Vec3 &origin)
	{
		const mjData *d = data_.get();
		model::Pose pose;
		for (int s = 0; s < kSegmentCount; ++s) {
			pose.position[s] = toVec(d->xpos + 3 * body_[s]) - origin;
			pose.rotation[s] = toQuat(d->xquat + 4 * body_[s]);
		}
		clip.frames.push_back(model::postureFromPose(pose));
		clip.com.push_back(com() - origin);
		const auto &hs = hinges();
		for (size_t i = 0; i < hs.size(); ++i) {
			double q = d->qpos[qadr_[i]];
			clip.maxLimitExcess = std::max({clip.maxLimitExcess, hs[i].lo - q, q - hs[i].hi});
		}
	}

	// Which feet touch the floor; records the first non-foot floor contact.
	std::array<bool, 2> feetDown() const
	{
		std::array<bool, 2> down{false, false};
		const mjData *d = data_.get();
		for (int i = 0; i < d->ncon; ++i) {
			int g1 = d->contact[i].geom1, g2 = d->contact[i].geom2;
			int other = g1 == floorGeom_ ? g2 : g2 == floorGeom_ ? g1 : -1;
			for (int f = 0; f < 2; ++f)
				if (other == footGeom_[f])
					down[f] = true;
		}
		return down;
	}
	void groundCheck(double clipT, ReactionClip &, bool recording)
	{
		if (ground_ || !recording)
			return;
		const mjData *d = data_.get();
		for (int i = 0; i < d->ncon; ++i) {
			int g1 = d->contact[i].geom1, g2 = d->contact[i].geom2;
			int other = g1 == floorGeom_ ? g2 : g2 == floorGeom_ ? g1 : -1;
			if (other >= 0 && other != footGeom_[0] && other != footGeom_[1] && d->contact[i].dist < 0.0) {
				ground_ = clipT;
				return;
			}
		}
	}

	void setGains(double scale)
	{
		for (size_t i = 0; i < act_.size(); ++i) {
			model_->actuator_gainprm[act_[i] * mjNGAIN] = kp_[i] * scale;
			model_->actuator_biasprm[act_[i] * mjNBIAS + 1] = -kp_[i] * scale;
			model_->dof_damping[dadr_[i]] = kd_[i] * std::max(scale, 0.5);
			model_->actuator_forcerange[2 * act_[i]] = -force_[i] * scale;
			model_->actuator_forcerange[2 * act_[i] + 1] = force_[i] * scale;
		}
	}

	void setTarget(const std::string &name, double value)
	{
		const auto &hs = hinges();
		for (size_t i = 0; i < hs.size(); ++i)
			if (hs[i].name == name) {
				data_->ctrl[act_[i]] = std::clamp(value, hs[i].lo, hs[i].hi);
				return;
			}
	}

	// Leg IK with the pelvis at @pelvisPos, rotated by @pelvisRot (world),
	// putting the ankle at @ankle (world) with the sole level at @footYaw.
	void legIk(int side, const Vec3 &pelvisPos, const Quat &pelvisRot, const Vec3 &ankle, const Quat &footRot)
	{
		const int thighSeg = model::kLThigh + 4 * side;
		const Vec3 hip = pelvisPos + pelvisRot * skel_.offset[thighSeg];
		Vec3 p = glm::conjugate(pelvisRot) * (ankle - hip);
		const double reach = thigh_ + shin_;
		double L = glm::length(p);
		const Vec3 dir = L > 1e-6 ? p / L : Vec3(0, -1, 0);
		L = std::clamp(L, 0.35 * reach, 0.995 * reach);
		const double knee =
			M_PI - std::acos(std::clamp((thigh_ * thigh_ + shin_ * shin_ - L * L) / (2 * thigh_ * shin_), -1.0, 1.0));
		const double gamma =
			std::acos(std::clamp((thigh_ * thigh_ + L * L - shin_ * shin_) / (2 * thigh_ * L), -1.0, 1.0));
		const double cg = std::cos(gamma), sg = std::sin(gamma);
		const double b = std::asin(std::clamp(dir.x / cg, -1.0, 1.0));
		const double y1 = -cg * std::cos(b), z1 = -sg;
		const double a = wrapPi(std::atan2(dir.z, dir.y) - std::atan2(z1, y1));
		const std::string pre = side ? "r" : "l";
		setTarget(pre + "thigh_x", a);
		setTarget(pre + "thigh_z", b);
		setTarget(pre + "thigh_y", 0.0);
		setTarget(pre + "shin_x", knee);
		// Ankle: the foot's local rotation that levels the sole.
		const Quat hipQ = model::rotvecToQuat(Vec3(a, 0, 0)) * model::rotvecToQuat(Vec3(0, 0, b));
		const Quat kneeQ = model::rotvecToQuat(Vec3(knee, 0, 0));
		const Quat local = glm::conjugate(pelvisRot * hipQ * kneeQ) * footRot;
		const Vec3 u = local * Vec3(0, 1, 0);
		setTarget(pre + "foot_z", std::asin(std::clamp(-u.x, -1.0, 1.0)));
		setTarget(pre + "foot_x", std::atan2(u.z, u.y));
	}

	Vec3 ankleOf(int side) const { return toVec(data_->xpos + 3 * body_[model::kLFoot + 4 * side]); }

	void control(double t, bool afterImpact, bool reflexes, double clipT)
	{
		mjData *d = data_.get();
		const auto &hs = hinges();
		const Vec3 c = com();
		const Vec3 v = (c - prevCom_) * kStepRate;
		prevCom_ = c;
		if (mode_ == Mode::Fall) {
			for (size_t i = 0; i < hs.size(); ++i)
				d->ctrl[act_[i]] = stance_[i];
			return;
		}
		const int pelvis = body_[model::kPelvis];
		const Vec3 pelvisPos = toVec(d->xpos + 3 * pelvis);
		const Quat pelvisRot = toQuat(d->xquat + 4 * pelvis);
		const Vec3 fwd = pelvisRot * Vec3(0, 0, 1);
		const double yaw = std::atan2(fwd.x, fwd.z);
		const Quat upright = model::rotvecToQuat(Vec3(0, yaw, 0));
		// Falling: the trunk tilts too far or the pelvis sinks.
		const Vec3 up = toQuat(d->xquat + 4 * body_[model::kChest]) * Vec3(0, 1, 0);
		const double tilt = std::acos(std::clamp(up.y, -1.0, 1.0));
		if (afterImpact && (tilt > opt_.fallTilt || pelvisPos.y < opt_.fallHeight * standHeight_)) {
			mode_ = Mode::Fall;
			setGains(opt_.fallGain);
			for (size_t i = 0; i < hs.size(); ++i)
				d->ctrl[act_[i]] = stance_[i];
			return;
		}
		const auto down = feetDown();
		const Vec3 xcom = c + v * std::sqrt(legLength_ / kGravity);
		// Upper body: the stance, with the arms thrown against a loss of
		// balance: forward when the XcoM runs backwards (and back when it
		// runs forwards), both raised sideways when it runs sideways.
		{
			const Vec3 e = xcom - c;
			const double ez = e.x * std::sin(yaw) + e.z * std::cos(yaw);
			const double ex = e.x * std::cos(yaw) - e.z * std::sin(yaw);
			const double forward = reflexes ? std::clamp(-opt_.armGain * ez, -0.6, 1.2) : 0.0;
			const double raise = reflexes ? std::clamp(opt_.armGain * std::abs(ex), 0.0, 1.0) : 0.0;
			for (size_t i = 0; i < hs.size(); ++i) {
				if (hs[i].segment >= model::kLThigh)
					continue;
				double target = stance_[i];
				const bool left = hs[i].segment == model::kLUpperArm, right = hs[i].segment == model::kRUpperArm;
				if ((left || right) && hs[i].axis.y != 0.0)
					target += left ? -forward : forward; // the left arm swings forward about -Y
				if ((left || right) && hs[i].axis.z != 0.0)
					target += left ? raise : -raise;
				d->ctrl[act_[i]] = std::clamp(target, hs[i].lo, hs[i].hi);
			}
		}
		std::vector<P2> pts;
		for (int f = 0; f < 2; ++f)
			if (down[f])
				for (const Vec3 &k : soleCorners(f))
					pts.push_back({k.x, k.z});
		const auto hull = convexHull(pts);
		const double outside = outsideDistance(hull, {xcom.x, xcom.z});
		if (!standOffsetSet_) {
			// Stand with the CoM half-way from the ankles to the middle of
			// the soles (3 cm in front of the ankles for 1.75 m), as people
			// do: the heel is only a quarter of the foot behind the ankle.
			standOffset_ = pelvisRot * Vec3(0.0, 0.0, 0.5 * box_[0].centre.z);
			standOffset_.y = 0.0;
			footSpacing_ = 0.9 * std::hypot(ankleOf(0).x - ankleOf(1).x, ankleOf(0).z - ankleOf(1).z);
			standOffsetSet_ = true;
		}
		if (mode_ == Mode::Balance) {
			if (reflexes && opt_.stepping && steps_ < opt_.maxSteps && outside > opt_.stepMargin &&
			    t - lastTouchdown_ > 0.1 && (down[0] || down[1])) {
				startStep(xcom, c, clipT);
			} else if (afterImpact && outside > 0.35 && (!opt_.stepping || steps_ >= opt_.maxSteps)) {
				mode_ = Mode::Fall;
				setGains(opt_.fallGain);
				return;
			}
		}
		Vec3 target = pelvisPos;
		target.y = standHeight_;
		if (mode_ == Mode::Balance && steps_ > 0) {
			// After a step the feet are apart: hold them where they are by
			// leg IK, the pelvis upright and moved so the XcoM goes back
			// over the middle of the soles.
			Vec3 centre(0.0);
			for (int f = 0; f < 2; ++f)
				centre += 0.5 * (ankleOf(f) + upright * Vec3(0.0, 0.0, box_[f].centre.z));
			Vec3 shift = kPostStepGain * (centre - xcom);
			shift.y = 0.0;
			const double len = glm::length(shift);
			if (len > kPostStepShift)
				shift *= kPostStepShift / len;
			target += shift;
			legIk(0, target, upright, ankleOf(0), upright);
			legIk(1, target, upright, ankleOf(1), upright);
			return;
		}
		if (mode_ == Mode::Balance) {
			// Ankle and hip strategy: tilt both legs (ankles against hips,
			// the pelvis level) so the XcoM goes back over the standing point.
			const Vec3 mid = 0.5 * (ankleOf(0) + ankleOf(1));
			const Vec3 err = xcom - (mid + standOffset_);
			const double ez = err.x * std::sin(yaw) + err.z * std::cos(yaw);
			const double ex = err.x * std::cos(yaw) - err.z * std::sin(yaw);
			const double h = std::max(c.y - mid.y, 0.3);
			// Clamped: beyond that the foot would roll onto its edge and
			// lose the floor (the centre of pressure cannot leave the sole).
			const double pitch = std::clamp(-kBalanceGain * ez / h, -opt_.ankleLimit, opt_.ankleLimit);
			const double roll = std::clamp(kBalanceGain * ex / h, -opt_.ankleLimit, opt_.ankleLimit);
			for (size_t i = 0; i < hs.size(); ++i) {
				if (hs[i].segment < model::kLThigh)
					continue;
				double target = stance_[i];
				const bool hip = hs[i].segment == model::kLThigh || hs[i].segment == model::kRThigh;
				const bool foot = hs[i].segment == model::kLFoot || hs[i].segment == model::kRFoot;
				if (hs[i].axis.x != 0.0 && (hip || foot))
					target += hip ? pitch : -pitch;
				if (hs[i].axis.z != 0.0 && (hip || foot))
					target += hip ? roll : -roll;
				d->ctrl[act_[i]] = std::clamp(target, hs[i].lo, hs[i].hi);
			}
			return;
		}
		// Swing.
		const double s = (t - swingStart_) / opt_.swingTime;
		if (s < 0.6) {
			// Keep aiming at the capture point while it moves.
			swingTarget_ = stepTarget(xcom, c, (0.7 - s) * opt_.swingTime);
		}
		// The foot travels in the first 70 % of the swing and comes down
		// over the rest, on an arc 6 cm high.
		const double h = std::clamp(s, 0.0, 1.0), hx = std::clamp(s / 0.7, 0.0, 1.0);
		const double ease = hx * hx * (3 - 2 * hx);
		Vec3 ankle = swingFrom_ + (swingTarget_ - swingFrom_) * ease;
		ankle.y = swingFrom_.y + (s < 1.0 ? 0.06 * std::sin(M_PI * h) : -0.01 * std::min(1.0, (s - 1.0) * 5));
		// Stance leg: the pelvis upright at the standing height.
		legIk(1 - swing_, target, upright, ankleOf(1 - swing_), upright);
		// The swing leg's IK uses the pelvis as it is, so the foot lands
		// where aimed even while the trunk pitches.
		legIk(swing_, pelvisPos, pelvisRot, ankle, upright);
		if (!down[swing_])
			lifted_ = true;
		if ((s > 0.7 && lifted_ && down[swing_]) || (s > 0.95 && down[swing_]) || s > 2.0) {
			mode_ = Mode::Balance;
			lastTouchdown_ = t;
		}
	}

	// Where the swing ankle should land, @remaining s before touchdown.
	Vec3 stepTarget(const Vec3 &xcom, const Vec3 &com, double remaining) const
	{
		const int stance = 1 - swing_;
		const Vec3 stanceAnkle = ankleOf(stance);
		// On one foot the capture point runs away from the centre of
		// pressure (the stance sole's middle) as e^(w t), w = sqrt(g / l):
		// aim at where it will be at touchdown, a little beyond.
		const Quat prq = toQuat(data_->xquat + 4 * body_[model::kPelvis]);
		const Vec3 cop = stanceAnkle + prq * Vec3(0.0, 0.0, box_[stance].centre.z);
		const double grow = std::exp(std::sqrt(kGravity / legLength_) * (std::max(remaining, 0.0) + opt_.stepLead));
		Vec3 capture = cop + (xcom - cop) * grow;
		Vec3 e = capture - com;
		e.y = 0;
		const double el = glm::length(e);
		e = el > 1e-6 ? e / el : Vec3(0);
		Vec3 target(capture.x + opt_.stepBeyond * e.x, swingFrom_.y, capture.z + opt_.stepBeyond * e.z);
		// Not across the stance foot: keep the standing foot spacing laterally in the
		// pelvis frame, and within 0.8 leg lengths of it.
		const Quat pr = toQuat(data_->xquat + 4 * body_[model::kPelvis]);
		Vec3 side = pr * Vec3(1, 0, 0);
		side.y = 0;
		side = glm::normalize(side);
		const double sign = swing_ == 0 ? 1.0 : -1.0; // left foot on +X
		Vec3 rel = target - stanceAnkle;
		rel.y = 0;
		double lateral = glm::dot(rel, side) * sign;
		if (lateral < footSpacing_)
			rel += side * sign * (footSpacing_ - lateral);
		const double maxStep = 0.8 * legLength_;
		if (glm::length(rel) > maxStep)
			rel *= maxStep / glm::length(rel);
		target = stanceAnkle + rel;
		target.y = swingFrom_.y;
		return target;
	}

	void startStep(const Vec3 &xcom, const Vec3 &com, double clipT)
	{
		// A foot already off the floor swings; otherwise the foot on the
		// side the XcoM is heading leads, and a near tie (a straight forward
		// or backward push) is settled by the seed.
		const auto down = feetDown();
		Vec3 e = xcom - com;
		const Vec3 mid = 0.5 * (ankleOf(0) + ankleOf(1));
		double score[2];
		for (int f = 0; f < 2; ++f)
			score[f] = glm::dot(ankleOf(f) - mid, e);
		if (steps_ > 0)
			swing_ = 1 - swing_; // steps alternate
		else if (down[0] != down[1])
			swing_ = down[0] ? 1 : 0;
		else if (std::abs(score[0] - score[1]) < 1e-3 * glm::length(e) + 1e-4)
			swing_ = static_cast<int>(rng_() & 1);
		else
			swing_ = score[0] > score[1] ? 0 : 1;
		mode_ = Mode::Swing;
		lifted_ = false;
		swingStart_ = clipT + opt_.settleTime;
		swingFrom_ = ankleOf(swing_);
		swingTarget_ = stepTarget(xcom, com, 0.7 * opt_.swingTime);
		++steps_;
		if (!firstStep_)
			firstStep_ = clipT;
	}

	enum class Mode { Balance, Swing, Fall };
	static constexpr double kBalanceGain = 1.0;
	// After a step: pelvis target shift per metre of XcoM error, and its cap (m).
	static constexpr double kPostStepGain = 2.0, kPostStepShift = 0.15;

	const model::Skeleton &skel_;
	ReactionOptions opt_;
	std::mt19937_64 rng_;
	std::unique_ptr<mjModel, ModelDeleter> model_;
	std::unique_ptr<mjData, DataDeleter> data_;
	std::vector<int> qadr_, dadr_, act_;
	std::vector<double> stance_, kp_, kd_, force_;
	std::array<int, kSegmentCount> body_{};
	int floorGeom_ = -1;
	std::array<int, 2> footGeom_{};
	std::array<FootBox, 2> box_{};
	double stature_ = 0, thigh_ = 0, shin_ = 0, standHeight_ = 0, legLength_ = 1;
	Vec3 prevCom_{0.0}, standOffset_{0.0};
	bool standOffsetSet_ = false;
	Mode mode_ = Mode::Balance;
	int steps_ = 0, swing_ = 0;
	bool lifted_ = false;
	double footSpacing_ = 0.15;
	double swingStart_ = 0, lastTouchdown_ = -1;
	Vec3 swingFrom_{0.0}, swingTarget_{0.0};
	std::optional<double> firstStep_, ground_;
};

} // namespace

const std::vector<Hinge> &hinges()
{
	static const std::vector<Hinge> h = buildHinges();
	return h;
}

const char *outcomeName(Outcome o)
{
	switch (o) {
	case Outcome::Recover: return "recover";
	case Outcome::Step: return "step";
	case Outcome::Fall: return "fall";
	}
	return "recover";
}

std::string ragdollMjcf(const model::Skeleton &skel)
{
	const double H = statureOf(skel);
	const double scaleMass = skel.mass / kRefMass;
	const double scaleLen = H / kRefStature;
	model::Posture neutral;
	const auto capsules = model::collisionCapsules(skel, model::forwardKinematics(skel, neutral));
	const auto &hs = hinges();
	std::ostringstream x;
	x << "<mujoco model=\"doppel_ragdoll\">\n"
	  << " <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
	  << " <option timestep=\"" << num(1.0 / kStepRate) << "\" gravity=\"0 " << -kGravity
	  << " 0\" integrator=\"Euler\"/>\n"
	  << " <default>\n"
	  << "  <geom contype=\"1\" conaffinity=\"2\" condim=\"3\" friction=\"1 0.005 0.0001\"/>\n"
	  << "  <joint type=\"hinge\" limited=\"true\" armature=\"0.01\" solreflimit=\"0.004 1\"/>\n"
	  << " </default>\n"
	  << " <worldbody>\n"
	  << "  <geom name=\"floor\" type=\"plane\" size=\"50 50 0.1\" zaxis=\"0 1 0\" contype=\"2\" conaffinity=\"1\"/>\n";
	// Bodies nest in segment order (parents precede children).
	std::array<std::vector<int>, kSegmentCount> children;
	for (int s = 1; s < kSegmentCount; ++s)
		children[model::segmentParent(s)].push_back(s);
	auto emit = [&](auto &&self, int s, int depth) -> void {
		const std::string ind(2 + depth, ' ');
		const std::string name(model::segmentName(s));
		x << ind << "<body name=\"" << name << "\" pos=\"" << (s == 0 ? vec(Vec3(0.0)) : vec(skel.offset[s]))
		  << "\">\n";
		if (s == 0)
			x << ind << " <freejoint name=\"root\"/>\n";
		for (const Hinge &h : hs)
			if (h.segment == s)
				x << ind << " <joint name=\"" << h.name << "\" axis=\"" << vec(h.axis) << "\" range=\""
				  << num(h.lo) << " " << num(h.hi) << "\" damping=\"" << num(h.kd * scaleMass * scaleLen)
				  << "\"/>\n";
		const double mass = model::massFraction(s) * skel.mass;
		if (mass > 0.0) {
			const Mat3 I = cylinderInertia(mass, skel.tip[s], capsules[s].radius);
			x << ind << " <inertial pos=\"" << vec(skel.tip[s] * segmentCentreFraction(s)) << "\" mass=\""
			  << num(mass) << "\" fullinertia=\"" << num(I[0][0]) << " " << num(I[1][1]) << " "
			  << num(I[2][2]) << " " << num(I[1][0]) << " " << num(I[2][0]) << " " << num(I[2][1])
			  << "\"/>\n";
		}
		if (s == model::kLFoot || s == model::kRFoot) {
			const FootBox b = footBox(skel, s);
			x << ind << " <geom name=\"" << name << "_sole\" type=\"box\" pos=\"" << vec(b.centre)
			  << "\" size=\"" << vec(b.half) << "\"/>\n";
		} else if (s != model::kLToe && s != model::kRToe && s != model::kLClavicle &&
			   s != model::kRClavicle) {
			x << ind << " <geom name=\"" << name << "_capsule\" type=\"capsule\" fromto=\"0 0 0 "
			  << vec(skel.tip[s]) << "\" size=\"" << num(capsules[s].radius) << "\"/>\n";
		}
		for (int c : children[s])
			self(self, c, depth + 1);
		x << ind << "</body>\n";
	};
	emit(emit, 0, 0);
	x << " </worldbody>\n <actuator>\n";
	for (const Hinge &h : hs) {
		const double kp = h.kp * scaleMass * scaleLen, tau = h.torque * scaleMass * scaleLen;
		x << "  <position name=\"" << h.name << "\" joint=\"" << h.name << "\" kp=\"" << num(kp)
		  << "\" forcelimited=\"true\" forcerange=\"" << num(-tau) << " " << num(tau) << "\"/>\n";
	}
	x << " </actuator>\n</mujoco>\n";
	return x.str();
}

ReactionClip simulateReaction(const model::Skeleton &skel, const Push &push, const ReactionOptions &options)
{
	if (push.segment < 0 || push.segment >= kSegmentCount)
		throw std::invalid_argument("push: segment out of range");
	if (!(push.impulse >= 0.0) || !(push.duration > 0.0))
		throw std::invalid_argument("push: impulse must be >= 0 and duration > 0");
	const double perFrame = kStepRate / options.frameRate;
	if (!(options.frameRate > 0.0) || std::abs(perFrame - std::round(perFrame)) > 1e-9)
		throw std::invalid_argument("frame rate must divide " + num(kStepRate) + " Hz");
	Sim sim(skel, options);
	return sim.run(push);
}

} // namespace doppel::physics
