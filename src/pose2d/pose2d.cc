#include "df3d/pose2d/pose2d.h"

#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// One network input: a frame of a camera, as it is or flipped.
struct Item {
  int frame = 0;  // index from the experiment's first frame
  bool flipped = false;
};

// Streams a C-order array into a .npy file, checking every write.
class NpyStream {
 public:
  NpyStream(const fs::path& path, const std::string& descr, const std::vector<std::size_t>& shape)
      : path_(path), out_(path, std::ios::binary) {
    const std::string header = NpyHeader(descr, shape);
    Write(header.data(), header.size());
  }
  void Write(const void* data, std::size_t bytes) {
    out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
    if (!out_) ThrowInputError("{}: cannot write (disk full?)", path_.string());
  }
  void Close() {
    out_.close();
    if (!out_) ThrowInputError("{}: cannot write (disk full?)", path_.string());
  }

 private:
  fs::path path_;
  std::ofstream out_;
};

// points2d.csv from candidate 0 of candidates.npy, read back a block of frames at a time.
void WriteArgmax(const fs::path& candidates, const fs::path& out, const Experiment& e,
                 const Skeleton& skeleton) {
  const NpyHeaderInfo header = ReadNpyHeader(candidates);
  const std::size_t cameras = header.shape[0], frames = header.shape[1], joints = header.shape[2],
                    k = header.shape[3];
  const std::size_t per_frame = joints * k * 3;
  constexpr std::size_t kBlock = 256;
  std::vector<float> block;
  Points2DStreamWriter writer(out, skeleton);
  for (std::size_t f0 = 0; f0 < frames; f0 += kBlock) {
    const std::size_t n = std::min(kBlock, frames - f0);
    block.resize(cameras * n * per_frame);
    for (std::size_t c = 0; c < cameras; ++c) {
      ReadNpyData(candidates, header, (c * frames + f0) * per_frame * sizeof(float),
                  n * per_frame * sizeof(float), block.data() + c * n * per_frame);
    }
    for (std::size_t f = 0; f < n; ++f) {
      for (std::size_t c = 0; c < cameras; ++c) {
        for (std::size_t j = 0; j < joints; ++j) {
          const float* p = block.data() + (c * n + f) * per_frame + j * k * 3;
          if (!std::isfinite(p[0])) continue;
          writer.Add({e.first_frame + static_cast<int>(f0 + f), e.camera_ids[c], static_cast<int>(j), p[0],
                      p[1], p[2]});
        }
      }
    }
  }
  writer.Commit();
}

}  // namespace

cv::Mat NetworkInput(const cv::Mat& grey, const ModelInfo& info, bool flipped) {
  cv::Mat resized;
  cv::resize(grey, resized, cv::Size(info.input_width, info.input_height), 0, 0, cv::INTER_AREA);
  if (flipped) cv::flip(resized, resized, 1);
  return resized;
}

Pose2dConfig Pose2dConfigFromConfig(const Config& config) {
  Pose2dConfig c;
  c.model = config.String("pose2d.model");
  c.detector.device = config.String("pose2d.device");
  c.detector.threads = static_cast<int>(config.Int("pose2d.threads"));
  c.options.batch = static_cast<int>(config.Int("pose2d.batch"));
  c.options.peaks.peaks = static_cast<int>(config.Int("pose2d.peaks"));
  c.options.peaks.min_value = static_cast<float>(config.Double("pose2d.min_peak"));
  c.options.heatmaps = config.Bool("pose2d.heatmaps");
  if (c.options.batch < 1 || c.options.peaks.peaks < 1 || c.detector.threads < 0) {
    ThrowInputError("pose2d: batch and peaks must be >= 1 and threads >= 0 (got {}, {}, {})", c.options.batch,
                    c.options.peaks.peaks, c.detector.threads);
  }
  return c;
}

std::vector<bool> CameraPasses(const RigSetup& setup, int camera_index, int network_joints) {
  const RigCamera& camera = setup.rig.cameras.at(camera_index);
  const int joints = setup.skeleton.num_joints();
  bool own = false, other = false;
  for (int j = 0; j < joints; ++j) {
    if (!setup.visible(camera_index, j)) continue;
    (j < network_joints ? own : other) = true;
  }
  std::vector<bool> passes;
  if (own && !camera.mirrored) passes.push_back(false);
  if (other || (own && camera.mirrored)) passes.push_back(true);
  return passes;
}

Pose2dStats RunPose2d(const Experiment& e, const RigSetup& setup, Detector& detector,
                      const Pose2dOptions& options) {
  const auto start = Clock::now();
  const ModelInfo& info = detector.info();
  const Skeleton& skeleton = setup.skeleton;
  const int net_joints = info.shape.joints, joints = skeleton.num_joints();
  if (net_joints != joints && 2 * net_joints != joints) {
    ThrowInputError("pose2d: the model has {} heatmaps, but skeleton '{}' has {} joints (expected {} or {})",
                    net_joints, skeleton.name(), joints, joints, joints / 2);
  }
  const int cameras = static_cast<int>(e.camera_ids.size()), frames = e.num_frames;
  const int k = options.peaks.peaks;
  Pose2dStats stats;
  stats.frames = frames;
  stats.cameras = cameras;
  const int rig_w = setup.rig.image_width, rig_h = setup.rig.image_height;
  if (e.width != rig_w || e.height != rig_h) {
    stats.warnings.push_back(
        fmt::format("{}: images are {}x{}, the rig's {}x{}: resized, and points reported in the rig's pixels",
                    e.images_dir().string(), e.width, e.height, rig_w, rig_h));
  }

  const fs::path target = options.output_dir.empty() ? e.output_dir() / "pose2d" : options.output_dir;
  fs::create_directories(target.parent_path());
  AtomicDirectory out(target);
  const fs::path dir = out.temporary_path();
  const std::size_t per_frame = static_cast<std::size_t>(joints) * k * 3;
  NpyStream candidates(dir / "candidates.npy", "<f4",
                       {static_cast<std::size_t>(cameras), static_cast<std::size_t>(frames),
                        static_cast<std::size_t>(joints), static_cast<std::size_t>(k), 3});
  std::unique_ptr<NpyStream> heatmaps;
  std::vector<std::uint8_t> heat_frame;
  int map_h = info.input_height / 4, map_w = info.input_width / 4;
  if (options.heatmaps) {
    heatmaps = std::make_unique<NpyStream>(
        dir / "heatmaps.npy", "|u1",
        std::vector<std::size_t>{static_cast<std::size_t>(cameras), static_cast<std::size_t>(frames),
                                 static_cast<std::size_t>(joints), static_cast<std::size_t>(map_h),
                                 static_cast<std::size_t>(map_w)});
  }

  FrameReader reader(e);
  std::size_t total_images = 0;
  std::vector<std::vector<bool>> passes(cameras);
  for (int c = 0; c < cameras; ++c) {
    passes[c] = CameraPasses(setup, c, net_joints);
    total_images += passes[c].size() * frames;
  }
  ProgressBar progress("pose2d", total_images, options.progress);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> block;  // candidates of the frames of one batch
  for (int c = 0; c < cameras; ++c) {
    const int batch_frames = std::max(1, options.batch / std::max<int>(1, passes[c].size()));
    for (int f0 = 0; f0 < frames; f0 += batch_frames) {
      const int n = std::min(batch_frames, frames - f0);
      std::vector<Item> items;
      std::vector<cv::Mat> inputs;
      for (int f = f0; f < f0 + n; ++f) {
        const cv::Mat grey = reader.Read(c, e.first_frame + f);
        for (const bool flipped : passes[c]) {
          items.push_back({f, flipped});
          inputs.push_back(NetworkInput(grey, info, flipped));
        }
      }
      const auto net_start = Clock::now();
      const Heatmaps maps = inputs.empty() ? Heatmaps{} : detector.Run(inputs);
      stats.network_seconds += Since(net_start);
      map_h = maps.height > 0 ? maps.height : map_h;
      map_w = maps.width > 0 ? maps.width : map_w;
      block.assign(static_cast<std::size_t>(n) * per_frame, nan);
      if (heatmaps) heat_frame.assign(static_cast<std::size_t>(n) * joints * map_h * map_w, 0);
      for (std::size_t i = 0; i < items.size(); ++i) {
        const Item& item = items[i];
        for (int m = 0; m < net_joints; ++m) {
          const int joint = item.flipped ? skeleton.mirror()[m] : m;
          if (!setup.visible(c, joint)) continue;
          const float* map = maps.map(static_cast<int>(i), m);
          float* dst = block.data() + static_cast<std::size_t>(item.frame - f0) * per_frame +
                       static_cast<std::size_t>(joint) * k * 3;
          int slot = 0;
          for (const Peak& p : FindPeaks(map, maps.height, maps.width, options.peaks)) {
            double x = MapToImage(p.x, maps.width, rig_w);
            if (item.flipped) x = rig_w - 1 - x;
            dst[3 * slot] = static_cast<float>(x);
            dst[3 * slot + 1] = static_cast<float>(MapToImage(p.y, maps.height, rig_h));
            dst[3 * slot + 2] = p.value;
            ++slot;
          }
          if (heatmaps) {
            std::uint8_t* h = heat_frame.data() +
                              ((static_cast<std::size_t>(item.frame - f0)) * joints + joint) * map_h * map_w;
            for (int y = 0; y < map_h; ++y) {
              for (int x = 0; x < map_w; ++x) {
                const float v = map[y * map_w + (item.flipped ? map_w - 1 - x : x)];
                h[y * map_w + x] = static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255));
              }
            }
          }
        }
        progress.Advance();
      }
      candidates.Write(block.data(), block.size() * sizeof(float));
      if (heatmaps) heatmaps->Write(heat_frame.data(), heat_frame.size());
      stats.images += static_cast<int>(items.size());
    }
  }
  candidates.Close();
  if (heatmaps) heatmaps->Close();
  progress.Finish();
  WriteArgmax(dir / "candidates.npy", dir / "points2d.csv", e, skeleton);
  out.Commit();
  stats.seconds = Since(start);
  return stats;
}

}  // namespace df3d
