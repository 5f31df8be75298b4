// render/video_writer.hpp - pictures to a video file through ffmpeg.
//
// ffmpeg runs as a child process fed raw RGBA frames through a pipe and
// writes H.264 (yuv420p) into a temporary file next to the output; finish()
// renames it into place once ffmpeg exits cleanly, so a failed run never
// leaves a half-written video under the output name.
#pragma once

#include <string>
#include <sys/types.h>

#include "render/image.hpp"

namespace doppel::render {

class VideoWriter {
public:
	// path ends in .mp4, .mkv or .mov (that picks the container); fps in
	// 1 .. 240; width and height even (H.264 yuv420p), 2 .. 8192. Throws
	// RenderError naming the path or the option when ffmpeg cannot start.
	VideoWriter(const std::string &path, int width, int height, double fps,
		    const std::string &ffmpeg = "ffmpeg");
	// Without finish(): stops ffmpeg and removes the temporary file.
	~VideoWriter();
	VideoWriter(const VideoWriter &) = delete;
	VideoWriter &operator=(const VideoWriter &) = delete;

	// Throws RenderError when the size differs or ffmpeg has gone away.
	void write(const Image &img);
	// Closes the pipe, waits for ffmpeg, renames the file. Throws
	// RenderError with ffmpeg's exit status when it failed.
	void finish();
	int frames() const { return frames_; }

private:
	void abandon();
	std::string path_, tmp_;
	int width_, height_;
	int fd_ = -1;
	pid_t pid_ = -1;
	int frames_ = 0;
};

} // namespace doppel::render
