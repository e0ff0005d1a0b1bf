// H.264 MP4 encoding by the ffmpeg command: raw RGB24 frames go down a pipe to its stdin.
#pragma once

#include <sys/types.h>

#include <string>

namespace armsim {

// The full path of `name` found on PATH (or `name` itself if it contains a '/' and is executable);
// empty if there is none.
std::string find_executable(const std::string& name);

class VideoEncoder {
 public:
  // Starts `ffmpeg` writing an MP4 to `path` (any name: the container is given explicitly, so a
  // temporary "x.mp4.partial" works). Throws InputError if ffmpeg is missing.
  VideoEncoder(const std::string& path, int width, int height, int fps, const std::string& ffmpeg = "ffmpeg");
  ~VideoEncoder();  // without finish(): stops ffmpeg (the caller deletes the unfinished file)
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  // One frame, width * height * 3 bytes, top row first. Throws std::runtime_error if ffmpeg
  // has gone away (its own message is on stderr).
  void write(const unsigned char* rgb);
  // Closes the pipe and waits; throws std::runtime_error unless ffmpeg exited with 0.
  void finish();
  long frames() const { return frames_; }

 private:
  void close_pipe();
  int width_, height_;
  int fd_ = -1;
  pid_t pid_ = -1;
  long frames_ = 0;
};

}  // namespace armsim
