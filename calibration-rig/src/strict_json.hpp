// strict_json.hpp - the JSON parse every doppel-calib reader uses
// (calibration.json, board JSON, lens presets). Strict like the box's and
// the host's readers, so that all of them read a file the same way: a NUL
// byte, bytes after the value and a key used twice in one object are
// errors. Internal to calibration-rig/src.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace doppel::calib
{

// Throws Error "PATH: not valid JSON (...)" or "PATH: KEY: duplicate key".
nlohmann::json parseStrictJson(const std::string &text, const std::string &path);

} // namespace doppel::calib
