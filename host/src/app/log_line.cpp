#include "app/log_line.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

namespace doppel::app {

namespace {

std::string jsonStr(const std::string &s)
{
	std::string o = "\"";
	for (char c : s) {
		if (c == '"' || c == '\\')
			o += '\\';
		if (static_cast<unsigned char>(c) < 0x20)
			continue;
		o += c;
	}
	return o + "\"";
}

void num(std::string &o, double v)
{
	char b[32];
	if (!std::isfinite(v))
		v = 0.0;
	std::snprintf(b, sizeof b, "%.4f", v);
	if (std::strcmp(b, "-0.0000") == 0)
		std::strcpy(b, "0.0000");
	o += b;
}

void vec(std::string &o, const model::Vec3 &v)
{
	o += '[';
	num(o, v.x);
	o += ',';
	num(o, v.y);
	o += ',';
	num(o, v.z);
	o += ']';
}

void segments(std::string &o, const model::Pose &p)
{
	o += '{';
	for (int s = 0; s < model::kSegmentCount; ++s) {
		if (s)
			o += ',';
		o += '"';
		o += model::segmentName(s);
		o += "\":";
		vec(o, p.position[static_cast<size_t>(s)]);
	}
	o += '}';
}

void weights(std::string &o, const control::PartWeights &w)
{
	o += '{';
	for (int p = 0; p < control::kPartCount; ++p) {
		if (p)
			o += ',';
		o += '"';
		o += control::partName(p);
		o += "\":";
		num(o, w[static_cast<size_t>(p)]);
	}
	o += '}';
}

} // namespace

const char *opponentModeName(control::Opponent::Mode m)
{
	switch (m) {
	case control::Opponent::Mode::kApproach:
		return "approach";
	case control::Opponent::Mode::kAttack:
		return "attack";
	case control::Opponent::Mode::kWait:
		return "wait";
	}
	return "wait";
}

std::string playingClip(const control::AvatarStatus &s, const control::MotionLibrary &lib)
{
	if (s.standingUp && lib.standUp)
		return lib.standUp->name;
	if (s.clip >= 0 && static_cast<size_t>(s.clip) < lib.reactions.size())
		return lib.reactions[static_cast<size_t>(s.clip)].motion.name;
	return "";
}

std::string logLine(const control::AvatarStatus &s, const control::MotionLibrary &lib,
		    const OpponentLog *opp, int hitsApplied)
{
	std::string o;
	o.reserve(2600);
	o += "{\"t\":";
	num(o, s.t);
	o += ",\"walk\":{\"state\":\"";
	o += walk::walkStateName(s.walk.state);
	o += "\",\"speed\":";
	num(o, s.walking ? s.walk.speed : 0.0);
	o += ",\"turn\":";
	num(o, s.walking ? s.walk.turn : 0.0);
	o += ",\"walking\":";
	o += s.walking ? "true" : "false";
	o += '}';
	o += ",\"reaction\":{\"phase\":\"";
	o += control::phaseName(s.phase);
	o += "\",\"type\":";
	const char *type = control::reactionTypeName(s.type);
	o += type ? std::string("\"") + type + "\"" : std::string("null");
	o += ",\"clip\":";
	const std::string clip = playingClip(s, lib);
	o += clip.empty() && !(s.standingUp && lib.standUp) && s.clip < 0 ? std::string("null") : jsonStr(clip);
	o += ",\"recovered_by_player\":";
	o += s.recoveredByPlayer ? "true" : "false";
	o += "},\"balance\":{\"xcom\":[";
	num(o, s.balance.xcom.x);
	o += ',';
	num(o, s.balance.xcom.z);
	o += "],\"inside\":";
	o += s.balance.inside ? "true" : "false";
	o += "},\"weights\":";
	weights(o, s.input);
	o += ",\"system_weights\":";
	weights(o, s.system);
	o += ",\"root\":";
	vec(o, s.pose.position[model::kPelvis]);
	o += ",\"heading\":";
	num(o, s.heading);
	o += ",\"segments\":";
	segments(o, s.pose);
	o += ",\"input_segments\":";
	segments(o, s.inputPose);
	o += ",\"feet_locked\":[";
	o += s.footLocked[0] ? "true," : "false,";
	o += s.footLocked[1] ? "true]" : "false]";
	o += ",\"impacts\":" + std::to_string(hitsApplied);
	if (opp && opp->pose) {
		o += ",\"opponent\":{\"root\":";
		vec(o, opp->pose->position[model::kPelvis]);
		o += ",\"mode\":\"";
		o += opponentModeName(opp->mode);
		o += "\",\"segments\":";
		segments(o, *opp->pose);
		o += '}';
	}
	o += "}\n";
	return o;
}

} // namespace doppel::app
