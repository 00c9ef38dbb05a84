// df3d capture at the rig's full rate: seven of Aravis' in-process fake cameras at 100 fps,
// 960x480 Mono8, for one 9 s trial, written as df3d writes them (Motion JPEG, images).
// Prints frames lost by df3d, the disk rate, CPU (cores busy, the fake cameras' own image
// generation included) and peak memory; one row per output format.
//   df3d_capture_bench [seconds=9] [out_dir=/tmp]
#include <fmt/core.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "df3d/capture/capture.h"
#include "df3d/io/config_files.h"

namespace {

namespace fs = std::filesystem;
using namespace df3d;

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

void Row(const std::string& name, const capture::TrialResult& r, double cpu) {
  std::int64_t frames = 0, dropped = 0;
  for (const auto& c : r.cameras) {
    frames += c.frames;
    dropped += c.dropped;
  }
  fmt::print("| {:<22} | {:>6} | {:>6} | {:>7} | {:>6.1f} | {:>7.0f} | {:>5.2f} | {:>10} | {:>9.0f} | {} |\n",
             name, r.expected_frames * static_cast<std::int64_t>(r.cameras.size()), frames, dropped,
             r.seconds, r.megabytes_per_s, cpu / r.seconds, r.peak_queue_frames, PeakRssMb(),
             r.error.value_or("-"));
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 9.0;
  const fs::path out = argc > 2 ? fs::path(argv[2]) : fs::temp_directory_path();
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  capture::TrialPlan plan;
  plan.frames = static_cast<std::int64_t>(seconds * rig.fps);
  fmt::print("7 in-process fake cameras, {}x{} Mono8 at {} fps, {} s ({} frames each)\n\n", rig.image_width,
             rig.image_height, rig.fps, seconds, plan.frames);
  fmt::print("| {:<22} | {:>6} | {:>6} | {:>7} | {:>6} | {:>7} | {:>5} | {:>10} | {:>9} | error |\n", "run",
             "frames", "kept", "dropped", "s", "MB/s", "cores", "peak queue", "peak MB");
  fmt::print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
  for (const std::string format : {"video", "images"}) {
    const fs::path folder = out / fmt::format("df3d-capture-bench-{}-{}", format, getpid());
    capture::CaptureOptions options;
    options.fake = 7;
    options.trigger = "free";
    options.writer.format = format;
    const double cpu = CpuSeconds();
    const capture::TrialResult r =
        capture::RecordTrial(folder, rig, "rig_deepfly3d.toml", plan, options, nullptr);
    Row("df3d capture, " + format, r, CpuSeconds() - cpu);
    fs::remove_all(folder);
  }
  return 0;
}
