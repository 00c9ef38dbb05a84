// Results to and from other tools: detections of DeepLabCut or SLEAP become df3d's pose2d
// stage; df3d's results are written in the layouts of Anipose and DeepLabCut.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "df3d/io/config_files.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"

namespace df3d::exchange {

// Writes <experiment>/df3d/pose2d/ as `df3d pose2d` would from `detections` (image pixels):
// points2d.csv and candidates.npy with one candidate per heatmap (the detection), for `frames`
// frames, and the stage's manifest entry, its inputs the `sources` (without settings, so that
// `df3d run` keeps them). InputError for a camera the rig lacks or a frame past `frames`.
void WriteImportedPose2d(const std::filesystem::path& experiment, std::vector<Detection2D> detections,
                         int frames, const RigSetup& setup, const std::vector<std::string>& sources,
                         const std::string& format);

// <experiment>/df3d/pose3d/points3d.csv; InputError naming it when it is missing.
Points3D ReadResultPoints3D(const std::filesystem::path& experiment, const Skeleton& skeleton);

// The experiment's best 2D detections: df3d/pose3d/points2d_corrected.csv, else
// df3d/pose2d/points2d.csv; empty if it has neither.
std::filesystem::path BestPoints2dPath(const std::filesystem::path& experiment);

// Anipose's project layout in `out`: pose-3d/<trial>.csv (per joint _x,_y,_z,_error,_ncams,_score,
// then M_00..M_22 and center_0..2 of an identity alignment, then fnum), angles/<trial>.csv and
// calibration/calibration.toml. `trial` names the files (the experiment folder's name).
// Returns the files written.
std::vector<std::filesystem::path> ExportAnipose(const std::filesystem::path& experiment,
                                                 const std::filesystem::path& out, const std::string& trial,
                                                 const RigSetup& setup);

// DeepLabCut CSVs in `out`, one per camera: camera_<c>DLC_df3d.csv of the corrected detections
// (df3d/pose3d/points2d_corrected.csv, else df3d/pose2d/points2d.csv). Returns the files written.
std::vector<std::filesystem::path> ExportDlc(const std::filesystem::path& experiment,
                                             const std::filesystem::path& out, const RigSetup& setup);

}  // namespace df3d::exchange
