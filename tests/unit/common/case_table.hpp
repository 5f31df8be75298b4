// case_table.hpp - reads the shared tables of good and bad files that two
// readers of one contract must agree on (tests/fixtures/calibration/,
// tests/fixtures/markersets/): one row per file, tab-separated
// "file<TAB>expected error substring (empty = must load)<TAB>legend",
// '#' lines are comments. Used by the tests on both sides of a contract.
#pragma once

#include <fstream>
#include <string>
#include <vector>

namespace doppel::test {

struct TableCase {
	std::string file, expect, legend;
};

// The rows of the table at @path; empty when it cannot be read.
inline std::vector<TableCase> readCaseTable(const std::string &path)
{
	std::vector<TableCase> rows;
	std::ifstream table(path);
	std::string row;
	while (std::getline(table, row)) {
		if (row.empty() || row[0] == '#')
			continue;
		size_t a = row.find('\t'), b = a == std::string::npos ? a : row.find('\t', a + 1);
		if (b == std::string::npos)
			continue;
		rows.push_back({row.substr(0, a), row.substr(a + 1, b - a - 1), row.substr(b + 1)});
	}
	return rows;
}

} // namespace doppel::test
