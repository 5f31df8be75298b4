// io/json_util.hpp - checked access to nlohmann::json values, so every
// parser reports "SOURCE: FIELD: PROBLEM" instead of a library exception.
#pragma once

#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>

#include "io/input_error.hpp"
#include "model/rotvec.hpp"

namespace doppel::io::json_util {

using nlohmann::json;

// Parse JSON text; throws InputError "SOURCE: JSON: <problem>". Strict, as
// every reader of the project's files is: a NUL byte, trailing bytes after
// the value, a key used twice in one object and an object of more than
// 1024 keys are errors.
json parse(const std::string &text, const std::string &source);
std::string readFile(const std::string &path);

// Frame numbers and times of a JSON Lines file must increase from line to
// line: a repeated or backward frame would make velocities infinite or
// negative. Throws "WHERE: frame: ..." or "WHERE: t: ...".
void checkFollows(int64_t frame, double t, int64_t prevFrame, double prevT, const std::string &where);
// JSON Lines: parse one line that must hold an object; "WHERE: JSON: ..."
// otherwise.
json parseObjectLine(const std::string &line, const std::string &where);
// Calls @parseLine(line, "SOURCE:LINE") for every non-blank line of @in, then
// throws InputError "SOURCE: read error" if the stream failed below it.
void forEachLine(std::istream &in, const std::string &source,
		 const std::function<void(const std::string &line, const std::string &where)> &parseLine);

// A number for a message: "%g", short even when it is huge.
std::string shortNumber(double v);

[[noreturn]] void fail(const std::string &source, const std::string &field, const std::string &problem);

const json &member(const json &obj, const char *key, const std::string &source, const std::string &field);
const json *optionalMember(const json &obj, const char *key);
double number(const json &v, const std::string &source, const std::string &field, double lo, double hi);
std::string string(const json &v, const std::string &source, const std::string &field);
model::Vec3 vec3(const json &v, const std::string &source, const std::string &field, double limit);

} // namespace doppel::io::json_util
