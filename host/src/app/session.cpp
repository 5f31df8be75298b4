#include "app/session.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "app/log_line.hpp"
#include "control/body_parts.hpp"
#include "render/posture_scene.hpp"
#include "solve/calibration_routine.hpp"

namespace doppel::app {

namespace {

model::Pose shifted(const model::Pose &p, const model::Vec3 &by)
{
	model::Pose o = p;
	for (auto &x : o.position)
		x += by;
	return o;
}

std::string fmt(const char *f, double a, double b = 0.0)
{
	char buf[96];
	std::snprintf(buf, sizeof buf, f, a, b);
	return buf;
}

} // namespace

HostSession::HostSession(solve::MarkerSet set, SessionConfig config, SessionLibrary library,
			 std::vector<control::Impact> hits)
	: set_(std::move(set)), cfg_(std::move(config)), lib_(std::move(library)), hits_(std::move(hits)),
	  lastSolved_(-std::numeric_limits<double>::infinity())
{
	markers_.resize(set_.markers.size());
	for (size_t k = 0; k < set_.markers.size(); ++k) {
		markers_[k].label = set_.markers[k].label;
		markers_[k].visible = false;
		markers_[k].hasPosition = false;
	}
}

HostSession::~HostSession() = default;

void HostSession::pushFrame(const solve::MarkerFrame &f)
{
	++framesIn_;
	if (!std::isfinite(f.t) || (haveFirst_ && f.t < lastT_)) {
		++outOfOrder_;
		return;
	}
	noteMarkers(f);
	if (!haveFirst_) {
		haveFirst_ = true;
		firstT_ = f.t;
	}
	lastT_ = f.t;
	if (!solver_) {
		if (f.t - firstT_ <= cfg_.sequence.calibrationSeconds) {
			window_.push_back(f);
			return;
		}
		calibrate();
	}
	solveOne(f);
	if (!avatar_ && !pending_.empty())
		start();
}

void HostSession::finishInput()
{
	if (!solver_ && !window_.empty())
		calibrate();
	if (!avatar_ && !pending_.empty())
		start();
}

double HostSession::calibrationProgress() const
{
	if (solver_)
		return 1.0;
	if (!haveFirst_ || cfg_.sequence.calibrationSeconds <= 0.0)
		return 0.0;
	return std::clamp((lastT_ - firstT_) / cfg_.sequence.calibrationSeconds, 0.0, 1.0);
}

void HostSession::calibrate()
{
	performer_ = solve::calibratePerformer(window_, set_, cfg_.sequence.calibration, &report_);
	solver_ = std::make_unique<solve::PoseSolver>(performer_, cfg_.sequence.solver);
	event(window_.back().t, "calibrated", report_.summary());
	std::vector<solve::MarkerFrame> w;
	w.swap(window_);
	for (const solve::MarkerFrame &f : w)
		solveOne(f);
}

void HostSession::solveOne(const solve::MarkerFrame &f)
{
	const solve::SolveResult r = solver_->solve(f);
	if (!r.valid)
		return;
	pending_.push_back(Solved{f.t, r.posture, r.confidence});
	lastSolved_ = f.t;
}

void HostSession::start()
{
	if (lib_.walkFor)
		lib_.motions.walk = lib_.walkFor(performer_.skeleton);
	avatar_ = std::make_unique<control::AvatarController>(performer_.skeleton, lib_.motions, cfg_.controller);
	const double t0 = pending_.front().t;
	const double firstZ = pending_.front().posture.rootPosition.z;
	feed(t0);
	lastTarget_ = buffer_.sample(t0);
	avatar_->reset(t0, lastTarget_);
	cfg_.opponent.start = model::Vec3(-cfg_.opponentSide, 0.0, firstZ + cfg_.opponentDistance);
	if (cfg_.hitsFromFirstFrame)
		for (control::Impact &h : hits_)
			h.t += firstT_;
	makeOpponent();
}

void HostSession::makeOpponent()
{
	opponent_.reset();
	opponentHit_.reset();
	shove_ = model::Vec3(0.0);
	if (lib_.opponentClip)
		opponent_ = std::make_unique<control::Opponent>(*lib_.opponentClip, lib_.opponentClip->skeleton,
								 cfg_.opponent, lib_.opponentWalk.get());
}

void HostSession::feed(double until)
{
	while (!pending_.empty() && pending_.front().t <= until + 1e-9) {
		buffer_.push(pending_.front().t, pending_.front().posture);
		confidence_ = pending_.front().confidence;
		pending_.pop_front();
	}
}

void HostSession::noteMarkers(const solve::MarkerFrame &f)
{
	for (render::Marker &m : markers_)
		m.visible = false;
	for (const solve::ObservedMarker &m : f.markers)
		if (m.marker >= 0 && static_cast<size_t>(m.marker) < markers_.size()) {
			render::Marker &r = markers_[static_cast<size_t>(m.marker)];
			r.p = m.position;
			r.visible = true;
			r.hasPosition = true;
		}
}

double HostSession::time() const { return avatar_->status().t; }
double HostSession::nextTime() const { return avatar_->nextTime(); }
double HostSession::dt() const { return avatar_->dt(); }
const control::AvatarStatus &HostSession::status() const { return avatar_->status(); }
const model::Skeleton &HostSession::avatarSkeleton() const
{
	return avatar_ ? avatar_->skeleton() : performer_.skeleton;
}

model::Pose HostSession::opponentPose() const { return shifted(opponent_->pose(), shove_); }

void HostSession::event(double t, std::string kind, std::string detail)
{
	events_.push_back(SessionEvent{t, std::move(kind), std::move(detail)});
}

control::Impact HostSession::frontHit(double impulse) const
{
	// From in front of the avatar, backwards along its heading.
	const double h = avatar_->status().heading;
	control::Impact hit;
	hit.segment = model::kChest;
	hit.direction = -model::Vec3(std::sin(h), 0.0, std::cos(h));
	hit.impulse = impulse;
	return hit;
}

void HostSession::apply(Action a)
{
	if (!avatar_)
		return;
	const double h = avatar_->status().heading;
	const model::Vec3 fwd(std::sin(h), 0.0, std::cos(h)), left(fwd.z, 0.0, -fwd.x);
	switch (a) {
	case Action::kTestHit: keyHits_.push_back(frontHit(cfg_.testHitImpulse)); break;
	case Action::kBigHit: keyHits_.push_back(frontHit(cfg_.bigHitImpulse)); break;
	case Action::kReset: resetPending_ = true; break;
	case Action::kOpponentPause:
		if (opponent_) {
			opponentPaused_ = !opponentPaused_;
			// The first step after a pause primes the opponent's velocity
			// estimates (its last avatar pose is from before the pause);
			// a contact found there is not a hit.
			resumed_ = !opponentPaused_;
		}
		break;
	case Action::kOpponentLeft: shove_ += left * cfg_.shove; break;
	case Action::kOpponentRight: shove_ -= left * cfg_.shove; break;
	case Action::kOpponentCloser: shove_ -= fwd * cfg_.shove; break;
	case Action::kOpponentFarther: shove_ += fwd * cfg_.shove; break;
	default: break;
	}
	if (!opponent_)
		shove_ = model::Vec3(0.0);
}

const control::AvatarStatus &HostSession::step()
{
	if (resetPending_) {
		resetPending_ = false;
		const double t = avatar_->status().t;
		avatar_->reset(t, buffer_.sample(t));
		keyHits_.clear();
		makeOpponent();
		opponentPaused_ = false;
		resumed_ = false;
		lastHit_.reset();
		event(t, "reset");
	}
	const double t = avatar_->nextTime();
	const control::AvatarStatus before = avatar_->status();
	auto hit = [&](const control::Impact &i, const char *source) {
		avatar_->impact(i);
		++applied_;
		lastHit_ = i;
		lastHitT_ = t;
		char b[96];
		std::snprintf(b, sizeof b, "%s %.1f N s (%s)", std::string(model::segmentName(i.segment)).c_str(),
			      i.impulse, source);
		event(t, "hit", b);
	};
	while (nextHit_ < hits_.size() && hits_[nextHit_].t <= t + 1e-9)
		hit(hits_[nextHit_++], "scripted");
	if (opponentHit_) {
		hit(*opponentHit_, "opponent");
		opponentHit_.reset();
	}
	for (const control::Impact &k : keyHits_)
		hit(k, "key");
	keyHits_.clear();
	feed(t);
	lastTarget_ = buffer_.sample(t);
	const control::AvatarStatus &s = avatar_->step(lastTarget_, confidence_ ? &*confidence_ : nullptr);
	if (opponent_ && !opponentPaused_) {
		opponentHit_ = opponent_->step(t, avatar_->dt(), avatar_->skeleton(), shifted(s.pose, -shove_));
		if (resumed_)
			opponentHit_.reset();
		resumed_ = false;
	}
	watch(before, s);
	return s;
}

void HostSession::watch(const control::AvatarStatus &b, const control::AvatarStatus &s)
{
	if (!b.walking && s.walking)
		event(s.t, "walk", "started");
	if (b.walking && !s.walking)
		event(s.t, "walk-stop", "");
	const char *type = control::reactionTypeName(s.type);
	if (b.phase == control::Phase::kNone && s.phase != control::Phase::kNone)
		event(s.t, "reaction", std::string("type ") + (type ? type : "-"));
	else if (s.type != b.type && type && s.phase != control::Phase::kNone)
		event(s.t, "reaction", std::string("type ") + type);
	if (s.clip >= 0 && s.clip != b.clip)
		event(s.t, "clip", playingClip(s, lib_.motions));
	if (!b.standingUp && s.standingUp)
		event(s.t, "stand-up", playingClip(s, lib_.motions));
	if (!b.recoveredByPlayer && s.recoveredByPlayer)
		event(s.t, "recovered", "by the player's step");
	if (b.phase != control::Phase::kNone && s.phase == control::Phase::kNone)
		event(s.t, "reaction-end", "");
}

int HostSession::advance(double until, const std::function<void()> &after)
{
	if (!avatar_)
		return 0;
	int n = 0;
	while (avatar_->nextTime() <= until + 1e-9) {
		step();
		if (after)
			after();
		++n;
	}
	return n;
}

std::string HostSession::logLine() const
{
	if (!opponent_)
		return app::logLine(avatar_->status(), lib_.motions, nullptr, applied_);
	const model::Pose p = opponentPose();
	OpponentLog o{&p, opponent_->mode()};
	return app::logLine(avatar_->status(), lib_.motions, &o, applied_);
}

render::Frame HostSession::frame() const
{
	render::Frame f;
	f.hud.box = box_;
	f.hud.notes = notes_;
	if (!avatar_) {
		// Calibrating: the prior body standing where the markers are.
		model::Vec3 c(0.0);
		int n = 0;
		for (const render::Marker &m : markers_)
			if (m.visible) {
				c += m.p;
				++n;
			}
		if (n)
			c /= double(n);
		f.avatar = render::guardOpponent(cfg_.sequence.calibration.prior.stature, c.x, c.z, 0.0);
		f.avatar.colour = render::Colour{0.55f, 0.58f, 0.62f};
		f.markers = markers_;
		f.hud.walkState = "none";
		f.hud.reactionPhase = "none";
		const solve::RoutineStepInfo &st = solve::routineStep(solve::RoutineStep::StandStill);
		f.hud.calibrationPrompt = std::string(st.prompt);
		f.hud.calibrationProgress = static_cast<float>(calibrationProgress());
		if (!haveFirst_)
			f.hud.notes.insert(f.hud.notes.begin(), "waiting for marker frames");
		return f;
	}
	const control::AvatarStatus &s = avatar_->status();
	f.avatar.skeleton = avatar_->skeleton();
	f.avatar.pose = s.pose;
	if (opponent_) {
		render::Character o;
		o.skeleton = opponent_->skeleton();
		o.pose = opponentPose();
		f.opponent = std::move(o);
	}
	// Markers: capture frame -> world by the transform that placed the
	// input (its pelvis in the capture frame and in the world).
	const model::Pose cap = model::forwardKinematics(avatar_->skeleton(), lastTarget_.posture);
	const model::Quat R = s.inputPose.rotation[model::kPelvis] * glm::conjugate(cap.rotation[model::kPelvis]);
	const model::Vec3 cp = cap.position[model::kPelvis], wp = s.inputPose.position[model::kPelvis];
	f.markers = markers_;
	for (render::Marker &m : f.markers)
		m.p = R * (m.p - cp) + wp;
	f.overlays.com = s.balance.com;
	f.overlays.xcom = s.balance.xcom;
	for (const control::Point2 &p : s.balance.support)
		f.overlays.supportPolygon.push_back(model::Vec3(p.x, 0.0, p.z));
	f.overlays.xcomInside = s.balance.inside;
	for (int side = 0; side < 2; ++side)
		if (s.footLocked[static_cast<size_t>(side)]) {
			model::Vec3 p = s.pose.position[side ? model::kRFoot : model::kLFoot];
			p.y = 0.0;
			f.overlays.contacts.push_back(render::Contact{p, model::Vec3(0.0, 1.0, 0.0), 0.0});
		}
	if (lastHit_ && s.t - lastHitT_ < 0.5)
		f.overlays.contacts.push_back(
			render::Contact{s.pose.position[static_cast<size_t>(lastHit_->segment)], -lastHit_->direction, 0.0});
	for (int p = 0; p < control::kPartCount; ++p) {
		render::PartWeight w;
		w.name = std::string(control::partName(p));
		w.value = static_cast<float>(s.input[static_cast<size_t>(p)]);
		for (int seg = 0; seg < model::kSegmentCount; ++seg)
			if (control::partOfSegment(seg) == p)
				w.segments.push_back(seg);
		f.overlays.weights.push_back(std::move(w));
	}
	f.hud.walkState = std::string(walk::walkStateName(s.walk.state));
	f.hud.walkSpeed = s.walking ? s.walk.speed : 0.0;
	const char *type = control::reactionTypeName(s.type);
	f.hud.reactionPhase = control::phaseName(s.phase);
	if (type && s.phase != control::Phase::kNone)
		f.hud.reactionPhase += std::string(" (type ") + type + ")";
	f.hud.reactionClip = playingClip(s, lib_.motions);
	if (opponentPaused_)
		f.hud.notes.push_back("opponent paused (P resumes)");
	if (lastHit_ && s.t - lastHitT_ < 1.0)
		f.hud.notes.push_back(fmt("hit: %.0f N s", lastHit_->impulse));
	return f;
}

} // namespace doppel::app
