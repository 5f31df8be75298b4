// io/input_error.hpp - the one exception type thrown by every host parser,
// and opening input files so that their failures read the same way.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

namespace doppel::io {

// A file, packet or line that failed validation. what() is one line in the
// form "SOURCE[:LINE]: FIELD: PROBLEM" (no trailing newline), ready to print.
class InputError : public std::runtime_error {
public:
	explicit InputError(const std::string &message) : std::runtime_error(message) {}
};

// Opens @path for reading. Throws InputError "PATH: cannot open file (REASON)"
// or "PATH: is a directory, not a file".
std::ifstream openInputFile(const std::string &path, std::ios::openmode mode = std::ios::in);
// Throws InputError "SOURCE: read error" when @in failed below the parser
// (an I/O error, not the end of the data).
void checkRead(const std::istream &in, const std::string &source);

} // namespace doppel::io
