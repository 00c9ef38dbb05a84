#include "avi_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string_view>

#include "df3d/util/error.h"

namespace df3d::capture {
namespace {

// Byte offsets of the fixed-size header (RIFF AVI 1.0, one stream).
constexpr std::uint64_t kHdrlListEnd =
    212;  // RIFF(12) + hdrl LIST(12) + avih(64) + strl LIST(12) + strh(64) + strf(48)
constexpr std::uint64_t kMoviFourcc = 220;  // the 'movi' fourcc; idx1 offsets count from here
constexpr std::uint64_t kFirstChunk = 224;
constexpr std::uint64_t kMaxFileBytes = 4000000000ULL;  // 32-bit RIFF sizes and idx1 offsets

class Bytes {
 public:
  void Fourcc(std::string_view code) { data_.insert(data_.end(), code.begin(), code.end()); }
  void U32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) data_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void U16(std::uint16_t v) {
    data_.push_back(static_cast<std::uint8_t>(v));
    data_.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  std::span<const std::uint8_t> span() const { return data_; }

 private:
  std::vector<std::uint8_t> data_;
};

[[noreturn]] void ThrowWriteError(const std::filesystem::path& path, int error) {
  if (error == ENOSPC || error == EDQUOT) {
    ThrowInputError("{}: the disk is full ({}); the frames written before are kept", path.string(),
                    std::strerror(error));
  }
  ThrowInputError("{}: cannot write the video: {}", path.string(), std::strerror(error));
}

}  // namespace

MjpegAviWriter::MjpegAviWriter(std::filesystem::path path, int width, int height, double fps,
                               int header_interval)
    : path_(std::move(path)), width_(width), height_(height), fps_(fps), header_interval_(header_interval) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) ThrowInputError("{}: cannot create the video: {}", path_.string(), std::strerror(errno));
  end_ = kFirstChunk;
  try {
    WriteHeader();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    ::unlink(path_.c_str());
    throw;
  }
}

MjpegAviWriter::~MjpegAviWriter() {
  if (fd_ < 0) return;
  try {
    Close();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
  }
}

void MjpegAviWriter::WriteAt(std::uint64_t offset, std::span<const std::uint8_t> data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n =
        ::pwrite(fd_, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) ThrowWriteError(path_, errno);
    if (n == 0) ThrowWriteError(path_, EIO);
    done += static_cast<std::size_t>(n);
  }
}

void MjpegAviWriter::WriteHeader() {
  const auto frames = static_cast<std::uint32_t>(index_.size());
  const auto micro_per_frame = static_cast<std::uint32_t>(std::lround(1e6 / fps_));
  const auto rate = static_cast<std::uint32_t>(std::lround(fps_ * 1000.0));
  const std::uint32_t frame_bytes =
      static_cast<std::uint32_t>(width_) * static_cast<std::uint32_t>(height_) * 3;
  Bytes h;
  h.Fourcc("RIFF");
  h.U32(static_cast<std::uint32_t>(end_ - 8));  // the final size is patched in by Close()
  h.Fourcc("AVI ");
  h.Fourcc("LIST");
  h.U32(static_cast<std::uint32_t>(kHdrlListEnd - 20));
  h.Fourcc("hdrl");
  h.Fourcc("avih");
  h.U32(56);
  h.U32(micro_per_frame);
  h.U32(static_cast<std::uint32_t>(largest_frame_ * fps_));  // max bytes per second
  h.U32(0);                                                  // padding granularity
  h.U32(0x10);                                               // AVIF_HASINDEX
  h.U32(frames);
  h.U32(0);  // initial frames
  h.U32(1);  // streams
  h.U32(largest_frame_);
  h.U32(static_cast<std::uint32_t>(width_));
  h.U32(static_cast<std::uint32_t>(height_));
  for (int i = 0; i < 4; ++i) h.U32(0);
  h.Fourcc("LIST");
  h.U32(static_cast<std::uint32_t>(kHdrlListEnd - 96));
  h.Fourcc("strl");
  h.Fourcc("strh");
  h.U32(56);
  h.Fourcc("vids");
  h.Fourcc("MJPG");
  h.U32(0);  // flags
  h.U16(0);  // priority
  h.U16(0);  // language
  h.U32(0);  // initial frames
  h.U32(1000);
  h.U32(rate);  // rate / scale = frames per second
  h.U32(0);     // start
  h.U32(frames);
  h.U32(largest_frame_);
  h.U32(0xFFFFFFFFu);  // quality: default
  h.U32(0);            // sample size: varies
  h.U16(0);
  h.U16(0);
  h.U16(static_cast<std::uint16_t>(width_));
  h.U16(static_cast<std::uint16_t>(height_));
  h.Fourcc("strf");
  h.U32(40);
  h.U32(40);  // BITMAPINFOHEADER
  h.U32(static_cast<std::uint32_t>(width_));
  h.U32(static_cast<std::uint32_t>(height_));
  h.U16(1);   // planes
  h.U16(24);  // bit count as MJPEG decoders expect
  h.Fourcc("MJPG");
  h.U32(frame_bytes);
  for (int i = 0; i < 4; ++i) h.U32(0);
  h.Fourcc("LIST");
  h.U32(static_cast<std::uint32_t>(end_ - kMoviFourcc));
  h.Fourcc("movi");
  DF3D_CHECK(h.span().size() == kFirstChunk);
  WriteAt(0, h.span());
}

void MjpegAviWriter::Write(std::span<const std::uint8_t> jpeg) {
  DF3D_CHECK(fd_ >= 0);
  const std::uint64_t padded = jpeg.size() + (jpeg.size() & 1);
  if (end_ + 8 + padded + 16 * (index_.size() + 1) + 8 > kMaxFileBytes) {
    ThrowInputError(
        "{}: the video reached the AVI limit of 4 GB at frame {}; record shorter trials or images",
        path_.string(), index_.size());
  }
  Bytes chunk;
  chunk.Fourcc("00dc");
  chunk.U32(static_cast<std::uint32_t>(jpeg.size()));
  WriteAt(end_, chunk.span());
  WriteAt(end_ + 8, jpeg);
  if (jpeg.size() & 1) {
    const std::uint8_t zero = 0;
    WriteAt(end_ + 8 + jpeg.size(), {&zero, 1});
  }
  index_.push_back({static_cast<std::uint32_t>(end_ - kMoviFourcc), static_cast<std::uint32_t>(jpeg.size())});
  largest_frame_ = std::max(largest_frame_, static_cast<std::uint32_t>(jpeg.size()));
  end_ += 8 + padded;
  if (header_interval_ > 0 && index_.size() % static_cast<std::size_t>(header_interval_) == 0) WriteHeader();
}

void MjpegAviWriter::Close() {
  if (fd_ < 0) return;
  Bytes idx;
  idx.Fourcc("idx1");
  idx.U32(static_cast<std::uint32_t>(16 * index_.size()));
  for (const IndexEntry& entry : index_) {
    idx.Fourcc("00dc");
    idx.U32(0x10);  // AVIIF_KEYFRAME
    idx.U32(entry.offset);
    idx.U32(entry.size);
  }
  const std::uint64_t movi_end = end_;
  WriteAt(movi_end, idx.span());
  // The header's sizes: RIFF covers the index too, the movi list ends before it.
  const std::uint64_t file_end = movi_end + idx.span().size();
  end_ = movi_end;
  WriteHeader();
  Bytes riff_size;
  riff_size.U32(static_cast<std::uint32_t>(file_end - 8));
  WriteAt(4, riff_size.span());
  end_ = file_end;
  const int fd = fd_;
  fd_ = -1;
  int synced = ::fsync(fd);
  while (synced != 0 && errno == EINTR) synced = ::fsync(fd);
  const int sync_error = errno;
  const int closed = ::close(fd);  // EINTR here still closes the file (Linux)
  if (synced != 0) ThrowWriteError(path_, sync_error);
  if (closed != 0 && errno != EINTR) ThrowWriteError(path_, errno);
}

}  // namespace df3d::capture
