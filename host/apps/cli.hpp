// apps/cli.hpp - the tiny option parser shared by the host tools:
// "--name value" and "--flag"; unknown options are an error.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>

#ifndef DOPPEL_DATA_DIR
#define DOPPEL_DATA_DIR "data"
#endif

namespace doppel::cli {

class Args {
public:
	// @valued: options that take a value; @flags: options that do not.
	Args(int argc, char **argv, std::set<std::string> valued, std::set<std::string> flags)
	{
		for (int i = 1; i < argc; ++i) {
			std::string a = argv[i];
			if (a == "-h" || a == "--help") {
				help_ = true;
				continue;
			}
			if (flags.count(a)) {
				values_[a] = "1";
			} else if (valued.count(a)) {
				if (i + 1 >= argc) {
					error_ = a + ": needs a value";
					return;
				}
				values_[a] = argv[++i];
			} else {
				error_ = a + ": unknown option (see --help)";
				return;
			}
		}
	}
	bool help() const { return help_; }
	const std::string &error() const { return error_; }
	bool has(const std::string &k) const { return values_.count(k) != 0; }
	std::string str(const std::string &k, const std::string &def) const
	{
		auto it = values_.find(k);
		return it == values_.end() ? def : it->second;
	}
	// Parse a number within [lo, hi]; on failure sets error() and returns def.
	double num(const std::string &k, double def, double lo, double hi)
	{
		auto it = values_.find(k);
		if (it == values_.end())
			return def;
		char *end = nullptr;
		double v = std::strtod(it->second.c_str(), &end);
		if (end == it->second.c_str() || *end != '\0' || !(v >= lo && v <= hi)) {
			error_ = k + ": '" + it->second + "' is not a number in [" + fmt(lo) + ", " + fmt(hi) + "]";
			return def;
		}
		return v;
	}

	// Parse a whole number within [lo, hi] ("1.5" and "1e3" are refused);
	// on failure sets error() and returns def.
	long long integer(const std::string &k, long long def, long long lo, long long hi)
	{
		auto it = values_.find(k);
		if (it == values_.end())
			return def;
		char *end = nullptr;
		errno = 0;
		long long v = std::strtoll(it->second.c_str(), &end, 10);
		if (end == it->second.c_str() || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
			error_ = k + ": '" + it->second + "' is not an integer in [" + std::to_string(lo) + ", " +
				 std::to_string(hi) + "]";
			return def;
		}
		return v;
	}

private:
	static std::string fmt(double v)
	{
		char b[32];
		std::snprintf(b, sizeof b, "%g", v);
		return b;
	}
	std::map<std::string, std::string> values_;
	bool help_ = false;
	std::string error_;
};

inline std::string dataPath(const std::string &rel) { return std::string(DOPPEL_DATA_DIR) + "/" + rel; }

} // namespace doppel::cli
