// The calibration stage: the fly as the calibration target.
//
//   1. the epipolar test rejects detections that cannot belong to one 3D point;
//   2. rounds of robust triangulation and bundle adjustment with a schedule that starts wide and
//      tightens: round k of R uses a Huber scale of huber_px * factor^(R-1-k) and trusts the
//      detections within outlier_px * factor^(R-1-k) of a consensus triangulation, so a rough
//      start can move before the loss gets tight; the rounds before the last on a subset of the
//      frames;
//   3. the reprojection errors before and after, per camera, of linear triangulation of every
//      detection (what DeepFly3D reports), and of the trusted ones.
#pragma once

#include <string>
#include <vector>

#include "df3d/calibrate/bundle_adjustment.h"
#include "df3d/calibrate/observations.h"
#include "df3d/calibrate/prune.h"
#include "df3d/io/config.h"

namespace df3d {

struct CalibrateOptions {
  EpipolarTestOptions epipolar;
  // Final threshold (pixels) on a detection's reprojection error to be trusted.
  double outlier_px = 30.0;
  // Rounds of triangulation and adjustment, and how much wider each earlier round is.
  int rounds = 3;
  double schedule_factor = 2.0;
  // The rounds before the last work on at most this many frames, spread over the recording (0:
  // all): they only need to bring the cameras close; the last round uses every frame.
  int coarse_frames = 60;
  // huber_px is the final round's scale.
  BundleAdjustmentOptions adjustment;
};

struct CameraCalibrationReport {
  int id = 0;
  int detections = 0;
  int trusted = 0;  // after the last round
  bool adjusted = false;
  double mean_before_px = 0.0;  // linear triangulation of every detection, initial cameras
  double mean_after_px = 0.0;   // the same with the adjusted cameras
  double trusted_mean_after_px = 0.0;
};

struct CalibrationRound {
  double huber_px = 0.0;
  double outlier_px = 0.0;
  int trusted = 0;
  BundleAdjustmentSummary adjustment;
};

struct CalibrationResult {
  CameraGroup cameras;
  std::vector<CameraCalibrationReport> per_camera;  // in the calibration's camera order
  ReprojectionStats before, after, trusted_after;
  int detections = 0;
  int tracks = 0;
  int epipolar_outliers = 0;
  int trusted = 0;
  std::vector<CalibrationRound> rounds;
  std::vector<std::string> warnings;  // e.g. a camera without detections, left as it was
  double seconds = 0.0;
};

// Calibrates `initial` to the detections of `set` (its inlier flags are rewritten). Throws
// InputError if the detections and the initial cameras give nothing to triangulate.
CalibrationResult Calibrate(ObservationSet set, const CameraGroup& initial, const Skeleton& skeleton,
                            const CalibrateOptions& options);

// The options of the [calibrate] section of `config`; reference_camera is a camera id of
// `cameras`. Throws InputError for a value out of range or an unknown joint or camera.
CalibrateOptions CalibrateOptionsFromConfig(const Config& config, const Skeleton& skeleton,
                                            const CameraGroup& cameras);

}  // namespace df3d
