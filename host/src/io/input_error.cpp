#include "io/input_error.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <istream>

namespace doppel::io {

std::ifstream openInputFile(const std::string &path, std::ios::openmode mode)
{
	std::error_code ec;
	if (std::filesystem::is_directory(path, ec))
		throw InputError(path + ": is a directory, not a file");
	errno = 0;
	std::ifstream in(path, mode);
	if (!in)
		throw InputError(path + ": cannot open file" +
				 (errno ? " (" + std::string(std::strerror(errno)) + ")" : std::string()));
	return in;
}

void checkRead(const std::istream &in, const std::string &source)
{
	if (in.bad())
		throw InputError(source + ": read error");
}

} // namespace doppel::io
