// Neurodata Without Borders (NWB 2.6.0) with the ndx-pose extension in 0.1's layout (nodes and edges
// in each PoseEstimation, which ndx-pose 0.2 maps to its Skeleton), written with the HDF5 library as
// pynwb would write it:
//
//   /general/devices/camera_<c>                      Device, one per camera of the rig
//   /processing/behavior                             ProcessingModule
//     PoseEstimation3D                               PoseEstimation: nodes, edges, camera links
//       <joint>                                      PoseEstimationSeries (frames x 3, millimetres
//                                                    stored, unit meters, conversion 0.001)
//     PoseEstimation2D_camera_<c>                    the corrected 2D detections, one per camera:
//       <joint>                                      (frames x 2) pixels, for the joints it sees
//     JointAngles                                    BehavioralTimeSeries
//       <angle>                                      TimeSeries (frames) in degrees
//
// Every series is timed by starting_time and the rig's frame rate (timestamps where frame numbers
// have gaps), frame 0 at session_start_time. NaN stays NaN. pynwb reads it after `import ndx_pose`
// (the file caches no specifications).
#pragma once

#include <filesystem>
#include <string>

#include "df3d/io/config_files.h"

namespace df3d::exchange {

// Writes <out>/<trial>.nwb from df3d/pose3d/points3d.csv (required), the corrected 2D detections
// (df3d/pose3d/points2d_corrected.csv, else df3d/pose2d/points2d.csv) and df3d/angles/angles.csv
// when they are there. Throws InputError naming the file for a missing points3d.csv or inputs
// whose frames disagree; nothing is left at <out>/<trial>.nwb then. Returns the file written.
std::filesystem::path ExportNwb(const std::filesystem::path& experiment, const std::filesystem::path& out,
                                const std::string& trial, const RigSetup& setup);

}  // namespace df3d::exchange
