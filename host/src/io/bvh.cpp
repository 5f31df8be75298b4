#include "io/bvh.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "io/input_error.hpp"

namespace doppel::io {

namespace {

constexpr size_t kMaxJoints = 1024;
constexpr size_t kMaxValues = 10'000'000;
constexpr double kMaxMagnitude = 1e6; // any number in the file

// Whitespace tokenizer that remembers line numbers for messages.
class Lexer {
public:
	Lexer(const std::string &text, const std::string &source) : text_(text), source_(source) {}

	// Next token, or "" at the end of input.
	std::string next()
	{
		skipSpace();
		size_t start = pos_;
		tokenLine_ = line_;
		while (pos_ < text_.size() && !isSpace(text_[pos_]))
			++pos_;
		return text_.substr(start, pos_ - start);
	}
	std::string expectToken(const std::string &field)
	{
		std::string t = next();
		if (t.empty())
			fail(field, "unexpected end of file");
		return t;
	}
	void expect(const char *word, const std::string &field)
	{
		std::string t = next();
		if (t != word)
			fail(field, "expected '" + std::string(word) + "', got '" + shorten(t) + "'");
	}
	double number(const std::string &field)
	{
		std::string t = expectToken(field);
		return parseNumber(t, field);
	}
	double parseNumber(const std::string &t, const std::string &field)
	{
		errno = 0;
		char *end = nullptr;
		double v = std::strtod(t.c_str(), &end);
		if (end != t.c_str() + t.size() || errno == ERANGE || !std::isfinite(v))
			fail(field, "not a finite number: '" + shorten(t) + "'");
		return v;
	}
	// An offset or motion value: lengths in any unit (mm included) and
	// angles in degrees stay far below 1e6; beyond it the value is garbage.
	double value(const std::string &t, const std::string &field)
	{
		double v = parseNumber(t, field);
		if (std::abs(v) > kMaxMagnitude)
			fail(field, "number out of range (|x| > 1e6): '" + shorten(t) + "'");
		return v;
	}
	double value(const std::string &field) { return value(expectToken(field), field); }
	// Rest of the current line (after skipping leading blanks), advancing past it.
	std::string restOfLine()
	{
		while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\r'))
			++pos_;
		size_t start = pos_;
		tokenLine_ = line_;
		while (pos_ < text_.size() && text_[pos_] != '\n')
			++pos_;
		std::string s = text_.substr(start, pos_ - start);
		if (pos_ < text_.size()) {
			++pos_;
			++line_;
		}
		return s;
	}
	bool atEnd()
	{
		skipSpace();
		return pos_ >= text_.size();
	}
	[[noreturn]] void fail(const std::string &field, const std::string &problem) const
	{
		throw InputError(source_ + ":" + std::to_string(tokenLine_) + ": " + field + ": " + problem);
	}
	int line() const { return tokenLine_; }

	static std::string shorten(const std::string &t)
	{
		std::string s = t.size() > 40 ? t.substr(0, 40) + "..." : t;
		for (char &c : s)
			if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) > 0x7e)
				c = '?';
		return s;
	}

private:
	static bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
	void skipSpace()
	{
		while (pos_ < text_.size() && isSpace(text_[pos_])) {
			if (text_[pos_] == '\n')
				++line_;
			++pos_;
		}
	}
	const std::string &text_;
	const std::string &source_;
	size_t pos_ = 0;
	int line_ = 1;
	int tokenLine_ = 1;
};

bool channelFromName(const std::string &s, BvhChannel *c)
{
	static const struct {
		const char *name;
		BvhChannel c;
	} table[] = {
		{"Xposition", BvhChannel::kXpos}, {"Yposition", BvhChannel::kYpos},
		{"Zposition", BvhChannel::kZpos}, {"Xrotation", BvhChannel::kXrot},
		{"Yrotation", BvhChannel::kYrot}, {"Zrotation", BvhChannel::kZrot},
	};
	for (const auto &e : table)
		if (s == e.name) {
			*c = e.c;
			return true;
		}
	return false;
}

void parseJointBody(Lexer &lx, BvhClip &clip, int self, int depth)
{
	if (depth > 256)
		lx.fail("HIERARCHY", "joints nested deeper than 256 levels");
	lx.expect("{", "joint '" + Lexer::shorten(clip.joints[self].name) + "'");
	lx.expect("OFFSET", "OFFSET");
	Vec3 off;
	for (int k = 0; k < 3; ++k)
		off[k] = lx.value("OFFSET");
	clip.joints[self].offset = off;
	lx.expect("CHANNELS", "CHANNELS");
	std::string countText = lx.expectToken("CHANNELS");
	double n = lx.parseNumber(countText, "CHANNELS");
	if (n != 0 && n != 3 && n != 6)
		lx.fail("CHANNELS", "joint '" + Lexer::shorten(clip.joints[self].name) + "' has " +
					    Lexer::shorten(countText) + " channels; allowed 0, 3 or 6");
	clip.joints[self].firstChannel = clip.channelCount;
	for (int k = 0; k < static_cast<int>(n); ++k) {
		std::string t = lx.expectToken("CHANNELS");
		BvhChannel c;
		if (!channelFromName(t, &c))
			lx.fail("CHANNELS", "unknown channel '" + Lexer::shorten(t) + "'");
		for (BvhChannel prev : clip.joints[self].channels)
			if (prev == c)
				lx.fail("CHANNELS", "channel '" + t + "' listed twice");
		clip.joints[self].channels.push_back(c);
	}
	clip.channelCount += static_cast<int>(n);
	for (;;) {
		std::string t = lx.expectToken("HIERARCHY");
		if (t == "}")
			return;
		if (t == "JOINT") {
			if (clip.joints.size() >= kMaxJoints)
				lx.fail("JOINT", "more than 1024 joints");
			BvhJoint j;
			j.name = lx.expectToken("JOINT");
			if (j.name == "{")
				lx.fail("JOINT", "missing joint name");
			if (clip.find(j.name) >= 0)
				lx.fail("JOINT", "duplicate joint name '" + Lexer::shorten(j.name) + "'");
			j.parent = self;
			clip.joints.push_back(j);
			parseJointBody(lx, clip, static_cast<int>(clip.joints.size()) - 1, depth + 1);
		} else if (t == "End") {
			lx.expect("Site", "End Site");
			if (clip.joints[self].hasEnd)
				lx.fail("End Site", "joint '" + Lexer::shorten(clip.joints[self].name) +
							    "' has two End Sites");
			lx.expect("{", "End Site");
			lx.expect("OFFSET", "End Site OFFSET");
			Vec3 e;
			for (int k = 0; k < 3; ++k)
				e[k] = lx.value("End Site OFFSET");
			lx.expect("}", "End Site");
			clip.joints[self].hasEnd = true;
			clip.joints[self].endOffset = e;
		} else {
			lx.fail("HIERARCHY", "expected JOINT, End Site or '}', got '" + Lexer::shorten(t) + "'");
		}
	}
}

} // namespace

int BvhClip::find(const std::string &name) const
{
	for (size_t i = 0; i < joints.size(); ++i)
		if (joints[i].name == name)
			return static_cast<int>(i);
	return -1;
}

BvhClip parseBvh(const std::string &text, const std::string &source)
{
	Lexer lx(text, source);
	BvhClip clip;
	lx.expect("HIERARCHY", "HIERARCHY");
	lx.expect("ROOT", "ROOT");
	BvhJoint root;
	root.name = lx.expectToken("ROOT");
	clip.joints.push_back(root);
	parseJointBody(lx, clip, 0, 0);
	if (clip.channelCount == 0)
		lx.fail("CHANNELS", "the hierarchy has no channels");
	lx.expect("MOTION", "MOTION");
	lx.expect("Frames:", "Frames");
	double frames = lx.number("Frames");
	if (frames < 0 || frames != std::floor(frames))
		lx.fail("Frames", "must be a whole number >= 0");
	if (frames * clip.channelCount > static_cast<double>(kMaxValues))
		lx.fail("Frames", "more than 1e7 values");
	clip.frameCount = static_cast<int>(frames);
	lx.expect("Frame", "Frame Time");
	lx.expect("Time:", "Frame Time");
	clip.frameTime = lx.number("Frame Time");
	if (!(clip.frameTime > 0.0 && clip.frameTime <= 10.0))
		lx.fail("Frame Time", "must be in (0, 10] seconds");
	lx.restOfLine();
	// Reserve for what is likely there, not for what a header claims.
	clip.values.reserve(std::min<size_t>(static_cast<size_t>(clip.frameCount), text.size() / 8 + 1) *
			    static_cast<size_t>(clip.channelCount));
	int got = 0;
	while (!lx.atEnd()) {
		std::string line = lx.restOfLine();
		if (got >= clip.frameCount)
			lx.fail("MOTION", "more frame lines than Frames: " + std::to_string(clip.frameCount));
		std::istringstream ss(line);
		std::string tok;
		int n = 0;
		while (ss >> tok) {
			if (n >= clip.channelCount)
				lx.fail("MOTION", "frame " + std::to_string(got) + " has more than " +
							  std::to_string(clip.channelCount) + " values");
			clip.values.push_back(lx.value(tok, "MOTION"));
			++n;
		}
		if (n != clip.channelCount)
			lx.fail("MOTION", "frame " + std::to_string(got) + " has " + std::to_string(n) +
						  " values, expected " + std::to_string(clip.channelCount));
		++got;
	}
	if (got != clip.frameCount)
		throw InputError(source + ": MOTION: file has " + std::to_string(got) +
				 " frame lines but Frames: says " + std::to_string(clip.frameCount));
	return clip;
}

BvhClip loadBvh(const std::string &path)
{
	std::ifstream in = openInputFile(path, std::ios::binary);
	std::ostringstream ss;
	ss << in.rdbuf();
	checkRead(in, path);
	return parseBvh(ss.str(), path);
}

BvhPose bvhForwardKinematics(const BvhClip &clip, int frame)
{
	const double *v = clip.frame(frame);
	const double deg = M_PI / 180.0;
	BvhPose pose;
	size_t n = clip.joints.size();
	pose.position.resize(n);
	pose.rotation.resize(n);
	for (size_t i = 0; i < n; ++i) {
		const BvhJoint &j = clip.joints[i];
		Vec3 t = j.offset;
		Quat r(1.0, 0.0, 0.0, 0.0);
		for (size_t k = 0; k < j.channels.size(); ++k) {
			double x = v[j.firstChannel + k];
			switch (j.channels[k]) {
			case BvhChannel::kXpos: t.x += x; break;
			case BvhChannel::kYpos: t.y += x; break;
			case BvhChannel::kZpos: t.z += x; break;
			case BvhChannel::kXrot: r = r * glm::angleAxis(x * deg, Vec3(1, 0, 0)); break;
			case BvhChannel::kYrot: r = r * glm::angleAxis(x * deg, Vec3(0, 1, 0)); break;
			case BvhChannel::kZrot: r = r * glm::angleAxis(x * deg, Vec3(0, 0, 1)); break;
			}
		}
		if (j.parent < 0) {
			pose.position[i] = t;
			pose.rotation[i] = r;
		} else {
			pose.position[i] = pose.position[j.parent] + pose.rotation[j.parent] * t;
			pose.rotation[i] = glm::normalize(pose.rotation[j.parent] * r);
		}
	}
	return pose;
}

Vec3 eulerZyxFromQuat(const Quat &q)
{
	model::Mat3 m = glm::mat3_cast(glm::normalize(q));
	// Element (row r, col c) is m[c][r] in glm.
	double r20 = m[0][2], r21 = m[1][2], r22 = m[2][2], r10 = m[0][1], r00 = m[0][0];
	double r12 = m[2][1], r11 = m[1][1];
	double sb = std::max(-1.0, std::min(1.0, -r20));
	double b = std::asin(sb);
	double a, c;
	if (std::abs(sb) > 1.0 - 1e-12) {
		// Gimbal lock: only a + c (or a - c) is defined; put it all in c.
		a = 0.0;
		c = std::atan2(-r12, r11);
	} else {
		a = std::atan2(r10, r00);
		c = std::atan2(r21, r22);
	}
	return Vec3(a, b, c);
}

Vec3 nearestEulerZyx(const Vec3 &e, const Vec3 &reference)
{
	// (a, b, c) and (a + pi, pi - b, c + pi) are the same rotation; each
	// angle may also move by whole turns.
	auto wrapNear = [](double x, double ref) {
		return x + 2.0 * M_PI * std::round((ref - x) / (2.0 * M_PI));
	};
	Vec3 best(0.0);
	double bestDist = 1e300;
	const Vec3 candidates[2] = {e, Vec3(e.x + M_PI, M_PI - e.y, e.z + M_PI)};
	for (const Vec3 &c : candidates) {
		Vec3 w(wrapNear(c.x, reference.x), wrapNear(c.y, reference.y), wrapNear(c.z, reference.z));
		double d = glm::dot(w - reference, w - reference);
		if (d < bestDist) {
			bestDist = d;
			best = w;
		}
	}
	return best;
}

void writeBvh(std::ostream &out, const model::Skeleton &skel,
	      const std::vector<model::Posture> &frames, double frameTime)
{
	using namespace model;
	out << std::fixed << std::setprecision(6);
	auto indent = [&](int d) {
		for (int i = 0; i < d; ++i)
			out << '\t';
	};
	// Depth-first in segment order: children of s are the segments whose
	// parent is s, which appear after s in the fixed order.
	std::vector<int> order;
	auto emit = [&](auto &self, int s, int depth) -> void {
		order.push_back(s);
		indent(depth);
		out << (s == kPelvis ? "ROOT " : "JOINT ") << segmentName(s) << "\n";
		indent(depth);
		out << "{\n";
		Vec3 o = s == kPelvis ? Vec3(0.0) : skel.offset[s];
		indent(depth + 1);
		out << "OFFSET " << o.x << ' ' << o.y << ' ' << o.z << "\n";
		indent(depth + 1);
		if (s == kPelvis)
			out << "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n";
		else
			out << "CHANNELS 3 Zrotation Yrotation Xrotation\n";
		bool leaf = true;
		for (int c = s + 1; c < kSegmentCount; ++c)
			if (segmentParent(c) == s) {
				leaf = false;
				self(self, c, depth + 1);
			}
		if (leaf) {
			Vec3 t = skel.tip[s];
			indent(depth + 1);
			out << "End Site\n";
			indent(depth + 1);
			out << "{\n";
			indent(depth + 2);
			out << "OFFSET " << t.x << ' ' << t.y << ' ' << t.z << "\n";
			indent(depth + 1);
			out << "}\n";
		}
		indent(depth);
		out << "}\n";
	};
	out << "HIERARCHY\n";
	emit(emit, kPelvis, 0);
	out << "MOTION\nFrames: " << frames.size() << "\n";
	out << "Frame Time: " << std::setprecision(7) << frameTime << "\n" << std::setprecision(6);
	const double rad = 180.0 / M_PI;
	// Keep every channel continuous from frame to frame (pick the nearest of
	// the equivalent Euler triples), so Blender's interpolation does not spin
	// a joint the long way round at +-180 degrees.
	std::vector<Vec3> previous(kSegmentCount, Vec3(0.0));
	bool first = true;
	for (const Posture &m : frames) {
		out << m.rootPosition.x << ' ' << m.rootPosition.y << ' ' << m.rootPosition.z;
		for (int s : order) {
			Vec3 rv = s == kPelvis ? m.rootRotation : m.joints[jointOfSegment(s)];
			Vec3 e = eulerZyxFromQuat(rotvecToQuat(rv));
			if (!first)
				e = nearestEulerZyx(e, previous[s]);
			previous[s] = e;
			e *= rad;
			out << ' ' << e.x << ' ' << e.y << ' ' << e.z;
		}
		out << "\n";
		first = false;
	}
}

} // namespace doppel::io
