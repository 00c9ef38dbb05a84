// Reads and writes df3d's data files at the size of a real trial (900 frames x 7 cameras) and
// prints how long each takes: "name<TAB>median seconds<TAB>what", one line per operation.
// bench/io_bench.py runs it and times pandas/numpy on the very same files beside it.
//
//   df3d_io_bench OUTPUT_DIR [SAMPLE_DIR]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "df3d/io/config_files.h"
#include "df3d/io/experiment.h"
#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"

namespace {

double MedianSeconds(const std::function<void()>& work, int repeats = 5) {
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    work();
    times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

void Report(const char* name, double seconds, const char* what) {
  std::printf("%s\t%.6f\t%s\n", name, seconds, what);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR [SAMPLE_DIR]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path out = argv[1];
  std::filesystem::create_directories(out);
  const df3d::RigSetup fly = df3d::LoadRigSetup("rig_deepfly3d.toml");
  constexpr int kFrames = 900, kCameras = 7, kJoints = 38, kPeaks = 10;

  std::mt19937 rng(1);
  std::uniform_real_distribution<double> pixel(0.0, 900.0), score(0.0, 1.0);
  std::vector<df3d::Detection2D> detections;
  for (int f = 0; f < kFrames; ++f) {
    for (int c = 0; c < kCameras; ++c) {
      for (int j = 0; j < kJoints; ++j) {
        if (fly.visible(c, j)) detections.push_back({f, c, j, pixel(rng), pixel(rng), score(rng)});
      }
    }
  }
  const auto points2d = out / "points2d.csv";
  Report("points2d_write", MedianSeconds([&] { df3d::WritePoints2D(points2d, detections, fly.skeleton); }),
         "points2d.csv, 900 frames x 7 cameras");
  std::size_t rows = 0;
  Report("points2d_read", MedianSeconds([&] { rows = df3d::ReadPoints2D(points2d, fly.skeleton).size(); }),
         "points2d.csv, checked rows");
  if (rows != detections.size()) return 1;

  df3d::Points3D points = df3d::Points3D::Unknown(kFrames, kJoints);
  for (int f = 0; f < kFrames; ++f) {
    for (int j = 0; j < kJoints; ++j) {
      points.SetPosition(f, j, {pixel(rng) / 300.0, pixel(rng) / 300.0, pixel(rng) / 300.0});
      points.error(f, j) = score(rng);
      points.ncams(f, j) = 3;
      points.score(f, j) = score(rng);
    }
  }
  const auto points3d = out / "points3d.csv";
  Report("points3d_write", MedianSeconds([&] { df3d::WritePoints3D(points3d, points, fly.skeleton); }),
         "points3d.csv, 900 frames x 38 joints");
  Report("points3d_read", MedianSeconds([&] { df3d::ReadPoints3D(points3d, fly.skeleton); }), "points3d.csv");

  std::vector<float> candidates(static_cast<std::size_t>(kCameras) * kFrames * kJoints * kPeaks * 3);
  for (auto& v : candidates) v = static_cast<float>(pixel(rng));
  const auto npy = out / "candidates.npy";
  const std::vector<std::size_t> shape = {kCameras, kFrames, kJoints, kPeaks, 3};
  Report("npy_write", MedianSeconds([&] { df3d::WriteNpy(npy, shape, candidates.data()); }),
         "candidates.npy, float32 (7, 900, 38, 10, 3)");
  Report("npy_read", MedianSeconds([&] { df3d::ReadNpy(npy); }), "candidates.npy");

  if (argc >= 3) {
    Report("discover_sample", MedianSeconds([&] { df3d::DiscoverExperiment(argv[2], fly.rig); }),
           "df3d info's checks on the sample (105 JPEG headers)");
  }
  return 0;
}
