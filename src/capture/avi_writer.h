// A Motion-JPEG AVI file, written one already-encoded JPEG frame at a time (private to capture).
//
// OpenCV's own MJPEG writer produces grey videos that FFmpeg misreads, and its FFmpeg writer
// cannot keep up with seven cameras at 100 fps on two cores, so df3d muxes the frames itself:
// a RIFF AVI 1.0 file with one video stream and an idx1 index, which OpenCV's VideoCapture
// (FFmpeg) reads. Every write is checked: a full disk is an InputError naming the file. The
// header is brought up to date every `header_interval` frames, so a file whose writer was killed
// still opens with the frames counted so far.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

namespace df3d::capture {

class MjpegAviWriter {
 public:
  // Creates (truncates) `path`. Throws InputError if it cannot be created.
  MjpegAviWriter(std::filesystem::path path, int width, int height, double fps, int header_interval = 100);
  ~MjpegAviWriter();
  MjpegAviWriter(const MjpegAviWriter&) = delete;
  MjpegAviWriter& operator=(const MjpegAviWriter&) = delete;

  // Appends one JPEG image (a complete JFIF stream) as the next frame.
  void Write(std::span<const std::uint8_t> jpeg);
  // Writes the index and the final header and closes the file (also done, without throwing, by
  // the destructor). Throws InputError if a write fails.
  void Close();

  int frames() const { return static_cast<int>(index_.size()); }
  std::uint64_t bytes() const { return end_; }

 private:
  struct IndexEntry {
    std::uint32_t offset;  // from the 'movi' fourcc
    std::uint32_t size;
  };
  void WriteAt(std::uint64_t offset, std::span<const std::uint8_t> data);
  void WriteHeader();

  std::filesystem::path path_;
  int fd_ = -1;
  int width_;
  int height_;
  double fps_;
  int header_interval_;
  std::uint64_t end_ = 0;
  std::uint32_t largest_frame_ = 0;
  std::vector<IndexEntry> index_;
};

}  // namespace df3d::capture
