#include "strict_json.hpp"

#include "doppel/calib/error.h"

#include <algorithm>
#include <vector>

namespace doppel::calib
{

nlohmann::json parseStrictJson(const std::string &text, const std::string &path)
{
	using nlohmann::json;
	if (text.find_first_not_of(" \t\r\n") == std::string::npos)
		throw Error(path + ": empty file, not JSON");
	if (size_t nul = text.find('\0'); nul != std::string::npos)
		throw Error(path + ": not valid JSON (NUL byte at byte " + std::to_string(nul) + ")");
	constexpr size_t kMaxMembers = 1024; // keys per object: far above any real file
	std::vector<std::vector<std::string>> keys; // per open object, innermost last
	auto checkKeys = [&](int, json::parse_event_t event, json &parsed) {
		if (event == json::parse_event_t::object_start) {
			keys.emplace_back();
		} else if (event == json::parse_event_t::object_end) {
			keys.pop_back();
		} else if (event == json::parse_event_t::key) {
			const std::string &k = parsed.get_ref<const std::string &>();
			auto &seen = keys.back();
			if (std::find(seen.begin(), seen.end(), k) != seen.end())
				throw Error(path + ": " + k + ": duplicate key");
			if (seen.size() >= kMaxMembers)
				throw Error(path + ": not valid JSON (an object with more than " +
				            std::to_string(kMaxMembers) + " keys)");
			seen.push_back(k);
		}
		return true;
	};
	try {
		return json::parse(text, checkKeys);
	} catch (const json::parse_error &e) {
		// The library's own text names its internals; the byte is what helps.
		throw Error(path + ": not valid JSON (syntax error at byte " + std::to_string(e.byte) + ")");
	} catch (const json::exception &) {
		throw Error(path + ": not valid JSON");
	}
}

} // namespace doppel::calib
