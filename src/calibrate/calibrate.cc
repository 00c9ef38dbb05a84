#include "df3d/calibrate/calibrate.h"

#include <fmt/core.h>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "df3d/io/config.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

// Trusts exactly the detections a consensus triangulation used, among those that passed the
// epipolar test.
int TrustUsed(const std::vector<char>& epipolar_ok, std::span<const TriangulatedPoint> points,
              ObservationSet* set) {
  int trusted = 0;
  for (std::size_t t = 0; t < set->tracks.size(); ++t) {
    const Track& track = set->tracks[t];
    for (int i = 0; i < track.count; ++i) {
      const int k = track.begin + i;
      const bool used = points[t].ok && (points[t].used >> i & 1u);
      set->inlier[k] = epipolar_ok[k] && used;
      trusted += set->inlier[k];
    }
  }
  return trusted;
}

int CountOk(std::span<const TriangulatedPoint> points) {
  int ok = 0;
  for (const auto& p : points) ok += p.ok;
  return ok;
}

}  // namespace

CalibrationResult Calibrate(ObservationSet set, const CameraGroup& initial, const Skeleton& skeleton,
                            const CalibrateOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const int threads = options.adjustment.threads;
  CalibrationResult result;
  result.detections = set.num_observations();
  result.tracks = static_cast<int>(set.tracks.size());
  result.cameras = initial;
  UseRadialModel(&result.cameras);

  // Two cameras in one place see no depth: the initial calibration is degenerate.
  for (std::size_t a = 0; a < result.cameras.cameras.size(); ++a) {
    for (std::size_t b = a + 1; b < result.cameras.cameras.size(); ++b) {
      const Camera& ca = result.cameras.cameras[a];
      const Camera& cb = result.cameras.cameras[b];
      if ((ca.Center() - cb.Center()).norm() <= 1e-9 * (1.0 + ca.Center().norm())) {
        ThrowInputError(
            "calibrate: cameras {} and {} of the initial calibration are in the same place: no depth "
            "can be triangulated (degenerate geometry)",
            ca.id, cb.id);
      }
    }
  }
  if (options.adjustment.refine_intrinsics) {
    for (const Camera& camera : result.cameras.cameras) {
      if (camera.intrinsics[0] > 10.0 * camera.width) {
        result.warnings.push_back(
            fmt::format("refine_intrinsics: camera {} is telephoto (f = {:.0f} px): focal length and "
                        "distance barely differ in "
                        "what the detections show, so the fit can match them while the 3D shape is off; hold "
                        "the focal lengths "
                        "unless they are unknown",
                        camera.id, camera.intrinsics[0]));
        break;
      }
    }
  }
  const Triangulator initial_linear(
      result.cameras, {.refine_iterations = 0, .weight_by_score = false, .subset_threshold_px = 0.0});
  const auto before = TriangulateTracks(set, initial_linear, false, threads);
  if (CountOk(before) == 0) {
    ThrowInputError(
        "calibrate: no joint can be triangulated: no frame has a joint seen by two cameras whose rays meet "
        "in front of them (check that the detections and the calibration belong together)");
  }
  result.before = ComputeReprojectionStats(set, initial_linear, before, false);
  std::vector<int> detected(skeleton.num_joints(), 0), triangulated(skeleton.num_joints(), 0);
  for (std::size_t t = 0; t < set.tracks.size(); ++t) {
    ++detected.at(set.tracks[t].joint);
    triangulated[set.tracks[t].joint] += before[t].ok;
  }
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (detected[j] > 0 && triangulated[j] == 0) {
      result.warnings.push_back(
          fmt::format("joint {} is never seen by two cameras: its {} detections take no part",
                      skeleton.joint_name(j), detected[j]));
    }
  }

  result.epipolar_outliers = RejectEpipolarOutliers(result.cameras, options.epipolar, &set);
  const std::vector<char> epipolar_ok = set.inlier;

  for (int round = 0; round < options.rounds; ++round) {
    const double widen = std::pow(options.schedule_factor, options.rounds - 1 - round);
    CalibrationRound r;
    r.huber_px = options.adjustment.huber_px * widen;
    r.outlier_px = options.outlier_px * widen;
    const Triangulator consensus(result.cameras, {.subset_threshold_px = r.outlier_px});
    const bool last = round == options.rounds - 1;
    ObservationSet round_set = SelectFrames(set, last ? 0 : options.coarse_frames);
    const std::vector<char> round_epipolar_ok = round_set.inlier;
    const auto points = TriangulateTracks(round_set, consensus, true, threads);
    r.trusted = TrustUsed(round_epipolar_ok, points, &round_set);
    BundleAdjustmentOptions adjustment = options.adjustment;
    adjustment.huber_px = r.huber_px;
    r.adjustment = AdjustBundle(round_set, points, skeleton, adjustment, &result.cameras);
    result.rounds.push_back(r);
  }

  // Which detections the final cameras trust, and the errors of every detection.
  const Triangulator consensus(result.cameras, {.subset_threshold_px = options.outlier_px});
  set.inlier = epipolar_ok;
  const auto trusted_points = TriangulateTracks(set, consensus, true, threads);
  result.trusted = TrustUsed(epipolar_ok, trusted_points, &set);
  result.trusted_after = ComputeReprojectionStats(set, consensus, trusted_points, true);
  const Triangulator final_linear(
      result.cameras, {.refine_iterations = 0, .weight_by_score = false, .subset_threshold_px = 0.0});
  const auto after = TriangulateTracks(set, final_linear, false, threads);
  result.after = ComputeReprojectionStats(set, final_linear, after, false);

  std::vector<int> trusted_per_camera(result.cameras.cameras.size(), 0);
  for (int i = 0; i < set.num_observations(); ++i)
    trusted_per_camera[set.observations[i].camera] += set.inlier[i];
  const auto& adjusted =
      result.rounds.empty() ? std::vector<int>{} : result.rounds.back().adjustment.cameras_adjusted;
  for (std::size_t c = 0; c < result.cameras.cameras.size(); ++c) {
    CameraCalibrationReport report;
    report.id = result.cameras.cameras[c].id;
    report.detections = result.before.count[c];
    report.trusted = trusted_per_camera[c];
    report.adjusted = std::find(adjusted.begin(), adjusted.end(), static_cast<int>(c)) != adjusted.end();
    report.mean_before_px = result.before.mean_px[c];
    report.mean_after_px = result.after.mean_px[c];
    report.trusted_mean_after_px = result.trusted_after.mean_px[c];
    if (!report.adjusted) {
      result.warnings.push_back(fmt::format(
          "camera {} has {} trusted detections of points seen twice: left as in the initial calibration",
          report.id, report.trusted));
    }
    result.per_camera.push_back(report);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

CalibrateOptions CalibrateOptionsFromConfig(const Config& config, const Skeleton& skeleton,
                                            const CameraGroup& cameras) {
  CalibrateOptions options;
  options.epipolar.threshold_px = config.Double("calibrate.epipolar_threshold_px");
  options.outlier_px = config.Double("calibrate.outlier_px");
  options.rounds = static_cast<int>(config.Int("calibrate.rounds"));
  options.schedule_factor = config.Double("calibrate.schedule_factor");
  options.coarse_frames = static_cast<int>(config.Int("calibrate.coarse_frames"));
  BundleAdjustmentOptions& a = options.adjustment;
  a.huber_px = config.Double("calibrate.huber_px");
  a.refine_distortion = config.Bool("calibrate.refine_distortion");
  a.refine_intrinsics = config.Bool("calibrate.refine_intrinsics");
  a.distortion_sigma = config.Double("calibrate.distortion_sigma");
  a.static_joints =
      MatchJoints(skeleton, config.String("calibrate.static_joints"), "calibrate.static_joints");
  a.bone_sigma = config.Double("calibrate.bone_sigma");
  a.symmetry_sigma = config.Double("calibrate.symmetry_sigma");
  a.max_iterations = static_cast<int>(config.Int("calibrate.max_iterations"));
  a.threads = static_cast<int>(config.Int("calibrate.threads"));
  const long long reference = config.Int("calibrate.reference_camera");
  if (reference >= 0) {
    a.reference_camera = -1;
    for (std::size_t c = 0; c < cameras.cameras.size(); ++c) {
      if (cameras.cameras[c].id == reference) a.reference_camera = static_cast<int>(c);
    }
    if (a.reference_camera < 0) ThrowInputError("calibrate.reference_camera = {}: no such camera", reference);
  }
  if (options.rounds < 1 || options.schedule_factor < 1.0 || !(a.huber_px > 0.0) ||
      !(options.outlier_px > 0.0)) {
    ThrowInputError(
        "calibrate: rounds must be >= 1, schedule_factor >= 1, huber_px and outlier_px > 0 (got {}, {}, {}, "
        "{})",
        options.rounds, options.schedule_factor, a.huber_px, options.outlier_px);
  }
  return options;
}

}  // namespace df3d
