// atomic_path.hpp - doppel-calib's outputs written atomically. Internal to
// calibration-rig/src.
#pragma once

#include "doppel/calib/error.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace doppel::calib
{

// A temporary file beside path (created at once, so a missing or read-only
// folder is reported with the system's reason before any work), renamed
// over path by commit(): a failed run never leaves a truncated output and
// never replaces a good one. The destructor removes an uncommitted temporary.
class AtomicPath
{
      public:
	explicit AtomicPath(const std::string &path) : path_(path)
	{
		struct stat st{};
		if (path.empty())
			throw Error("output file name is empty");
		if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
			throw Error(path + ": cannot create: is a directory");
		if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
			// A device or FIFO (/dev/null): written in place, never replaced.
			tmp_ = path;
			direct_ = true;
			return;
		}
		std::string t = path + ".tmp-XXXXXX";
		const int fd = ::mkstemp(t.data());
		if (fd < 0)
			throw Error(path + ": cannot create: " + std::strerror(errno));
		::close(fd);
		const mode_t mask = ::umask(0);
		::umask(mask);
		(void)::chmod(t.c_str(), 0666 & ~mask);
		tmp_ = t;
	}
	~AtomicPath()
	{
		if (!tmp_.empty() && !direct_)
			std::remove(tmp_.c_str());
	}
	AtomicPath(const AtomicPath &) = delete;
	AtomicPath &operator=(const AtomicPath &) = delete;
	const std::string &tmp() const { return tmp_; }
	void commit()
	{
		if (!direct_ && std::rename(tmp_.c_str(), path_.c_str()) != 0)
			throw Error(path_ + ": cannot write: " + std::strerror(errno));
		tmp_.clear();
	}

      private:
	std::string path_, tmp_;
	bool direct_ = false;
};

// Writes text to path atomically. Throws Error "PATH: cannot create: ..."
// or "PATH: write error (disk full?)"; the old file is then left as it was.
inline void writeTextAtomically(const std::string &path, const std::string &text)
{
	AtomicPath out(path);
	std::FILE *f = std::fopen(out.tmp().c_str(), "wb");
	if (!f)
		throw Error(path + ": cannot create: " + std::strerror(errno));
	const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
	if (std::fclose(f) != 0 || !ok)
		throw Error(path + ": write error (disk full?); the old file is left as it was");
	out.commit();
}

} // namespace doppel::calib
