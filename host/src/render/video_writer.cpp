// render/video_writer.cpp - see video_writer.hpp.
#include "render/video_writer.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "render/render_error.hpp"

extern char **environ;

namespace doppel::render {

namespace {

std::string containerOf(const std::string &path)
{
	auto dot = path.find_last_of('.');
	std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
	if (ext == "mp4")
		return "mp4";
	if (ext == "mkv")
		return "matroska";
	if (ext == "mov")
		return "mov";
	return "";
}

// write() all of it, with SIGPIPE blocked on this thread so a dead ffmpeg
// gives EPIPE instead of killing the process.
bool writeAll(int fd, const uint8_t *p, size_t n)
{
	sigset_t pipeSet, old;
	sigemptyset(&pipeSet);
	sigaddset(&pipeSet, SIGPIPE);
	pthread_sigmask(SIG_BLOCK, &pipeSet, &old);
	bool ok = true;
	while (n > 0) {
		ssize_t w = ::write(fd, p, n);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0) {
			ok = false;
			break;
		}
		p += w;
		n -= size_t(w);
	}
	if (!ok && errno == EPIPE) {
		// Take the pending SIGPIPE before unblocking.
		struct timespec zero = {0, 0};
		sigtimedwait(&pipeSet, nullptr, &zero);
	}
	pthread_sigmask(SIG_SETMASK, &old, nullptr);
	return ok;
}

} // namespace

VideoWriter::VideoWriter(const std::string &path, int width, int height, double fps, const std::string &ffmpeg)
	: path_(path), width_(width), height_(height)
{
	std::string container = containerOf(path);
	if (container.empty())
		throw RenderError(path + ": video output must end in .mp4, .mkv or .mov");
	if (width < 2 || height < 2 || width > 8192 || height > 8192 || width % 2 || height % 2)
		throw RenderError(path + ": video size " + std::to_string(width) + "x" + std::to_string(height) +
				  " must be even and within 2..8192");
	if (!(fps >= 1.0 && fps <= 240.0))
		throw RenderError(path + ": video frame rate must be within 1..240");
	tmp_ = path + ".tmp" + std::to_string(::getpid());
	// Fail here, with our message, when the folder cannot take the file
	// (ffmpeg would only say so after the first frame).
	int probe = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
	if (probe < 0)
		throw RenderError(path + ": cannot create it (" + std::strerror(errno) + ")");
	::close(probe);
	char size[32], rate[32];
	std::snprintf(size, sizeof size, "%dx%d", width, height);
	std::snprintf(rate, sizeof rate, "%.6g", fps);
	std::vector<std::string> args = {ffmpeg, "-nostdin", "-hide_banner", "-loglevel", "error", "-y",
					 "-f", "rawvideo", "-pix_fmt", "rgba", "-s", size, "-r", rate, "-i", "-",
					 "-c:v", "libx264", "-preset", "veryfast", "-crf", "20", "-pix_fmt", "yuv420p",
					 "-f", container};
	if (container == "mp4" || container == "mov")
		args.insert(args.end(), {"-movflags", "+faststart"});
	args.push_back(tmp_);
	std::vector<char *> argv;
	for (std::string &a : args)
		argv.push_back(a.data());
	argv.push_back(nullptr);

	int fds[2];
	if (::pipe2(fds, O_CLOEXEC) != 0) {
		int e = errno;
		std::remove(tmp_.c_str());
		throw RenderError(path + ": pipe: " + std::strerror(e));
	}
	posix_spawn_file_actions_t fa;
	posix_spawn_file_actions_init(&fa);
	posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
	pid_t pid = -1;
	int rc = posix_spawnp(&pid, ffmpeg.c_str(), &fa, nullptr, argv.data(), environ);
	posix_spawn_file_actions_destroy(&fa);
	::close(fds[0]);
	if (rc != 0) {
		::close(fds[1]);
		std::remove(tmp_.c_str());
		throw RenderError(path + ": cannot run " + ffmpeg + ": " + std::strerror(rc));
	}
	pid_ = pid;
	fd_ = fds[1];
}

VideoWriter::~VideoWriter() { abandon(); }

void VideoWriter::abandon()
{
	if (fd_ >= 0)
		::close(fd_);
	fd_ = -1;
	if (pid_ > 0) {
		::kill(pid_, SIGTERM);
		int st = 0;
		while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
		}
		pid_ = -1;
		std::remove(tmp_.c_str());
	}
}

void VideoWriter::write(const Image &img)
{
	if (fd_ < 0)
		throw RenderError(path_ + ": video already finished");
	if (img.width != width_ || img.height != height_)
		throw RenderError(path_ + ": frame of " + std::to_string(img.width) + "x" + std::to_string(img.height) +
				  ", the video is " + std::to_string(width_) + "x" + std::to_string(height_));
	if (!writeAll(fd_, img.rgba.data(), img.rgba.size())) {
		int e = errno;
		abandon();
		throw RenderError(path_ + ": ffmpeg stopped taking frames (" + std::strerror(e) + ")");
	}
	++frames_;
}

void VideoWriter::finish()
{
	if (pid_ < 0)
		throw RenderError(path_ + ": video already finished");
	::close(fd_);
	fd_ = -1;
	int st = 0;
	while (::waitpid(pid_, &st, 0) < 0 && errno == EINTR) {
	}
	pid_ = -1;
	if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
		std::remove(tmp_.c_str());
		throw RenderError(path_ + ": ffmpeg failed (" +
				  (WIFEXITED(st) ? "exit status " + std::to_string(WEXITSTATUS(st))
						 : std::string("killed by a signal")) +
				  ")");
	}
	if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
		int e = errno;
		std::remove(tmp_.c_str());
		throw RenderError(path_ + ": rename: " + std::strerror(e));
	}
}

} // namespace doppel::render
