// io/output_file.hpp - outputs written atomically: the data goes to a
// temporary file in the target's folder and is renamed over the target only
// by commit(), after every write, the flush and the close succeeded. A run
// that fails (an exception, a full disk, a crash) leaves the old file as it
// was and removes its temporary. "-" means standard output; an existing
// path that is not a regular file (a device such as /dev/null, a FIFO) is
// written in place, never replaced.
#pragma once

#include <fstream>
#include <ostream>
#include <string>

namespace doppel::io {

class OutputFile {
public:
	// Creates PATH.tmp-XXXXXX beside @path. Throws InputError
	// "PATH: cannot create file: REASON" (missing or read-only folder, a
	// directory named PATH).
	explicit OutputFile(const std::string &path);
	~OutputFile(); // removes the temporary unless committed
	OutputFile(const OutputFile &) = delete;
	OutputFile &operator=(const OutputFile &) = delete;

	std::ostream &stream();
	const std::string &path() const { return path_; }
	// Flush, close and rename into place. Throws InputError
	// "PATH: write error: REASON" (or "standard output: write error").
	void commit();

private:
	std::string path_, temp_;
	std::ofstream file_;
	bool committed_ = false;
};

// True when @a and @b name the same existing file (same device and inode):
// an output that would overwrite an input before it is read.
bool sameFile(const std::string &a, const std::string &b);

} // namespace doppel::io
