// df3d's calibration and triangulation, timed and measured; bench/calibrate_bench.sh runs it
// beside the scipy reference (bench/calibrate_reference.py) on the same inputs.
//
//   df3d_calibrate_bench real POINTS2D INITIAL_CALIBRATION
//       calibrate with the default configuration; one line "key value" per figure
//   df3d_calibrate_bench synth FRAMES SEED [section.key=value ...]
//       a synthetic fly walking forward, detections with 1 px noise and 10 % outliers, calibrated
//       from the rough rig; accuracy against the true cameras, and of the true cameras themselves;
//       with settings, only that configuration instead of the default variants
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "df3d/calibrate/calibrate.h"
#include "df3d/calibrate/evaluate.h"
#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/synth/recording.h"

namespace {

using namespace df3d;

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Linear triangulation of every track, best of 5: points per second.
double DltRate(const ObservationSet& set, const CameraGroup& cameras, int threads) {
  const Triangulator linear(cameras, {.refine_iterations = 0, .weight_by_score = false});
  double best = 1e30;
  for (int r = 0; r < 5; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const auto points = TriangulateTracks(set, linear, false, threads);
    best = std::min(best, Seconds(start));
    if (points.empty()) std::abort();
  }
  return static_cast<double>(set.tracks.size()) / best;
}

int Real(const char* points2d, const char* initial_file) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const CameraGroup initial = ReadCalibration(initial_file);
  const auto detections = ReadPoints2D(points2d, setup.skeleton);
  const ObservationSet set = GroupObservations(detections, initial, points2d, initial_file);
  const CalibrateOptions options = CalibrateOptionsFromConfig(Config(), setup.skeleton, initial);
  // Warm-up (page faults, thread start), then the timed run.
  Calibrate(set, initial, setup.skeleton, options);
  const auto start = std::chrono::steady_clock::now();
  const CalibrationResult result = Calibrate(set, initial, setup.skeleton, options);
  const double seconds = Seconds(start);
  std::printf("frames %d\npoints %zu\nobservations %d\n", set.last_frame - set.first_frame + 1,
              set.tracks.size(), set.num_observations());
  std::printf("calibrate_seconds %.4f\nbefore_mean_px %.4f\nafter_mean_px %.4f\n", seconds,
              result.before.overall_mean_px, result.after.overall_mean_px);
  for (const auto& c : result.per_camera) {
    if (c.detections > 0) std::printf("after_camera_%d_px %.4f\n", c.id, c.mean_after_px);
  }
  int iterations = 0;
  for (const auto& r : result.rounds) iterations += r.adjustment.iterations;
  std::printf("iterations %d\n", iterations);
  std::printf("dlt_points_per_s_1_thread %.0f\n", DltRate(set, initial, 1));
  std::printf("dlt_points_per_s %.0f\n", DltRate(set, initial, 0));
  return 0;
}

void PrintAccuracy(const char* name, const CalibrationAccuracy& a) {
  std::printf("%-22s %10.3f %10.4f %10.4f %10.4f %12.4f %10.3f\n", name, a.inlier_rmse_px, a.right_median,
              a.left_median, a.whole_median, a.max_centre_error, a.max_rotation_error_deg);
}

int Synth(int frames, std::uint64_t seed, const std::vector<std::string>& settings) {
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const synth::Recording recording = synth::MakeRecording(setup, synth::Behaviour::kForward, frames, seed);
  synth::NoisyOptions noise;
  noise.outlier_rate = 0.10;
  noise.swap_rate = 0.0;
  const auto detections = synth::NoisyDetections(recording.truth, setup.rig, setup.skeleton, noise, seed);
  const ObservationSet set = GroupObservations(detections, recording.rough_cameras, "synthetic", "rough");
  Config config;
  const CalibrateOptions options =
      CalibrateOptionsFromConfig(config, setup.skeleton, recording.rough_cameras);
  const double outlier_px = options.outlier_px;

  std::printf("synthetic fly, %d frames, seed %llu: %d detections (1 px noise, 10 %% outliers)\n", frames,
              static_cast<unsigned long long>(seed), set.num_observations());
  std::printf("%-22s %10s %10s %10s %10s %12s %10s\n", "cameras", "inl_rmse", "right_med", "left_med",
              "whole_med", "centre_err", "rot_deg");
  const auto& truth = recording.keypoints;
  PrintAccuracy("true", EvaluateCalibration(set, recording.true_cameras, recording.true_cameras,
                                            setup.skeleton, truth, outlier_px));
  PrintAccuracy("rough (start)", EvaluateCalibration(set, recording.rough_cameras, recording.true_cameras,
                                                     setup.skeleton, truth, outlier_px));
  struct Variant {
    const char* name;
    std::vector<std::string> settings;
  };
  std::vector<Variant> variants = {
      {"df3d (defaults)", {}},
      {"df3d no priors", {"calibrate.symmetry_sigma=0", "calibrate.static_joints="}},
      {"df3d static only", {"calibrate.symmetry_sigma=0"}},
      {"df3d + bone lengths", {"calibrate.bone_sigma=0.02"}},
  };
  if (!settings.empty()) variants = {{"df3d (settings given)", settings}};
  for (const auto& variant : variants) {
    Config c;
    for (const auto& s : variant.settings) c.Set(s);
    const CalibrateOptions o = CalibrateOptionsFromConfig(c, setup.skeleton, recording.rough_cameras);
    const auto start = std::chrono::steady_clock::now();
    const CalibrationResult result = Calibrate(set, recording.rough_cameras, setup.skeleton, o);
    const double seconds = Seconds(start);
    PrintAccuracy(variant.name, EvaluateCalibration(set, result.cameras, recording.true_cameras,
                                                    setup.skeleton, truth, outlier_px));
    std::printf("%-22s %.3f s\n", "", seconds);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc == 4 && std::string(argv[1]) == "real") return Real(argv[2], argv[3]);
    if (argc >= 4 && std::string(argv[1]) == "synth") {
      return Synth(std::atoi(argv[2]), std::strtoull(argv[3], nullptr, 10), {argv + 4, argv + argc});
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "df3d_calibrate_bench: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "usage: df3d_calibrate_bench real POINTS2D CALIBRATION | synth FRAMES SEED\n");
  return 2;
}
