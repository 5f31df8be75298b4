#include "io/output_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "io/input_error.hpp"

namespace doppel::io {

OutputFile::OutputFile(const std::string &path) : path_(path)
{
	if (path_ == "-")
		return;
	if (path_.empty())
		throw InputError("output file name is empty");
	struct stat st{};
	if (stat(path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
		throw InputError(path_ + ": cannot create file: is a directory");
	if (stat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
		// A device, pipe or socket (/dev/stdout, a FIFO): written in place,
		// never replaced by a rename.
		file_.open(path_, std::ios::out | std::ios::binary);
		if (!file_)
			throw InputError(path_ + ": cannot open for writing: " + std::strerror(errno));
		return;
	}
	std::vector<char> name(path_.begin(), path_.end());
	const char suffix[] = ".tmp-XXXXXX";
	name.insert(name.end(), suffix, suffix + sizeof suffix); // with the NUL
	int fd = mkstemp(name.data());
	if (fd < 0)
		throw InputError(path_ + ": cannot create file: " + std::strerror(errno));
	close(fd);
	temp_ = name.data();
	// mkstemp makes the file 0600; outputs are ordinary files (0666 & ~umask).
	mode_t mask = umask(0);
	umask(mask);
	(void)chmod(temp_.c_str(), 0666 & ~mask);
	file_.open(temp_, std::ios::out | std::ios::trunc | std::ios::binary);
	if (!file_) {
		std::remove(temp_.c_str());
		throw InputError(path_ + ": cannot create file");
	}
}

OutputFile::~OutputFile()
{
	if (!temp_.empty() && !committed_) {
		file_.close();
		std::remove(temp_.c_str());
	}
}

std::ostream &OutputFile::stream()
{
	if (path_ == "-")
		return std::cout;
	return file_;
}

void OutputFile::commit()
{
	if (path_ == "-") {
		if (!std::cout.flush())
			throw InputError("standard output: write error");
		return;
	}
	file_.flush();
	bool ok = static_cast<bool>(file_);
	file_.close();
	ok = ok && !file_.fail();
	if (temp_.empty()) { // written in place
		if (!ok)
			throw InputError(path_ + ": write error");
		committed_ = true;
		return;
	}
	if (!ok)
		throw InputError(path_ + ": write error (disk full?); the old file is left as it was");
	if (std::rename(temp_.c_str(), path_.c_str()) != 0)
		throw InputError(path_ + ": write error: rename: " + std::strerror(errno));
	committed_ = true;
}

bool sameFile(const std::string &a, const std::string &b)
{
	struct stat sa{}, sb{};
	if (a == "-" || b == "-" || stat(a.c_str(), &sa) != 0 || stat(b.c_str(), &sb) != 0)
		return false;
	return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

} // namespace doppel::io
