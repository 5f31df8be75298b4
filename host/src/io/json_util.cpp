#include "io/json_util.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>
#include <istream>

#include <cmath>
#include <fstream>
#include <sstream>

namespace doppel::io::json_util {

namespace {
constexpr size_t kMaxMembers = 1024;          // keys per object: far above any real file
constexpr size_t kMaxLineBytes = 1u << 20;     // a JSON Lines line (a frame is a few kB)
constexpr size_t kMaxFileBytes = 16u << 20;    // a whole JSON file (marker set, joint map)
} // namespace

void fail(const std::string &source, const std::string &field, const std::string &problem)
{
	throw InputError(source + ": " + field + ": " + problem);
}

json parse(const std::string &text, const std::string &source)
{
	// The parser would stop at a NUL and ignore the rest of the text.
	if (size_t nul = text.find('\0'); nul != std::string::npos)
		fail(source, "JSON", "NUL byte at byte " + std::to_string(nul));
	// Every object's keys so far, innermost last: a key seen twice is an
	// error (other readers of the same file may take the other value).
	std::vector<std::vector<std::string>> keys;
	auto checkKeys = [&](int, json::parse_event_t event, json &parsed) {
		switch (event) {
		case json::parse_event_t::object_start:
			keys.emplace_back();
			break;
		case json::parse_event_t::object_end:
			keys.pop_back();
			break;
		case json::parse_event_t::key: {
			const std::string &k = parsed.get_ref<const std::string &>();
			auto &seen = keys.back();
			if (std::find(seen.begin(), seen.end(), k) != seen.end())
				fail(source, "JSON", "duplicate key \"" + k + "\"");
			if (seen.size() >= kMaxMembers)
				fail(source, "JSON", "an object with more than " + std::to_string(kMaxMembers) + " keys");
			seen.push_back(k);
			break;
		}
		default:
			break;
		}
		return true;
	};
	try {
		return json::parse(text, checkKeys);
	} catch (const json::parse_error &e) {
		fail(source, "JSON", "syntax error at byte " + std::to_string(e.byte));
	} catch (const json::out_of_range &) {
		// A number the parser cannot hold, e.g. -0.01e351 (error 406).
		fail(source, "JSON", "number out of range");
	} catch (const json::exception &e) {
		fail(source, "JSON", e.what());
	}
}

void checkFollows(int64_t frame, double t, int64_t prevFrame, double prevT, const std::string &where)
{
	if (frame <= prevFrame)
		fail(where, "frame", std::to_string(frame) + " does not follow frame " + std::to_string(prevFrame) +
					     " (repeated or out of order)");
	if (t <= prevT)
		fail(where, "t", shortNumber(t) + " s is not after the previous frame's " + shortNumber(prevT) + " s");
}

json parseObjectLine(const std::string &line, const std::string &where)
{
	json j = parse(line, where);
	if (!j.is_object())
		fail(where, "JSON", "expected an object per line");
	return j;
}

void forEachLine(std::istream &in, const std::string &source,
		 const std::function<void(const std::string &line, const std::string &where)> &parseLine)
{
	// Lines are read into a bounded buffer: a file without newlines must not
	// make the reader hold all of it at once.
	std::vector<char> buf(kMaxLineBytes + 2);
	int n = 0;
	for (;;) {
		in.getline(buf.data(), static_cast<std::streamsize>(buf.size()));
		const size_t got = static_cast<size_t>(in.gcount());
		if (in.fail() && !in.eof() && got == buf.size() - 1)
			fail(source + ":" + std::to_string(n + 1), "line",
			     "longer than " + std::to_string(kMaxLineBytes) + " bytes");
		if (got == 0 && !in)
			break;
		++n;
		// gcount counts the newline when one ended the line; a NUL inside
		// stays in the text, and the JSON parse refuses it.
		const std::string line(buf.data(), in.eof() ? got : got - 1);
		if (line.find_first_not_of(" \t\r") != std::string::npos)
			parseLine(line, source + ":" + std::to_string(n));
		if (!in)
			break;
	}
	if (in.bad())
		fail(source, "read", "read error");
}

std::string shortNumber(double v)
{
	char buf[32];
	std::snprintf(buf, sizeof buf, "%g", v);
	return buf;
}

std::string readFile(const std::string &path)
{
	std::ifstream in = openInputFile(path, std::ios::binary);
	std::string text;
	char chunk[65536];
	while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
		text.append(chunk, static_cast<size_t>(in.gcount()));
		if (text.size() > kMaxFileBytes)
			fail(path, "file", "larger than " + std::to_string(kMaxFileBytes >> 20) + " MiB");
	}
	checkRead(in, path);
	return text;
}

const json &member(const json &obj, const char *key, const std::string &source, const std::string &field)
{
	if (!obj.is_object())
		fail(source, field.empty() ? "(document)" : field, "expected an object");
	auto it = obj.find(key);
	if (it == obj.end())
		fail(source, field.empty() ? key : field + "." + key, "missing");
	return *it;
}

const json *optionalMember(const json &obj, const char *key)
{
	if (!obj.is_object())
		return nullptr;
	auto it = obj.find(key);
	return it == obj.end() || it->is_null() ? nullptr : &*it;
}

double number(const json &v, const std::string &source, const std::string &field, double lo, double hi)
{
	if (!v.is_number())
		fail(source, field, "expected a number");
	double x = v.get<double>();
	if (!std::isfinite(x) || x < lo || x > hi) {
		std::ostringstream ss;
		ss << "value " << x << " out of range [" << lo << ", " << hi << "]";
		fail(source, field, ss.str());
	}
	return x;
}

std::string string(const json &v, const std::string &source, const std::string &field)
{
	if (!v.is_string())
		fail(source, field, "expected a string");
	return v.get<std::string>();
}

model::Vec3 vec3(const json &v, const std::string &source, const std::string &field, double limit)
{
	if (!v.is_array() || v.size() != 3)
		fail(source, field, "expected an array of 3 numbers");
	model::Vec3 out;
	for (int k = 0; k < 3; ++k)
		out[k] = number(v[k], source, field + "[" + std::to_string(k) + "]", -limit, limit);
	return out;
}

} // namespace doppel::io::json_util
