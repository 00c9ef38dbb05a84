// calibration.toml in aniposelib's layout: one [cam_{c}] table per camera with `name`,
// `size = [W, H]`, `matrix` (3x3), `distortions` (OpenCV k1, k2, p1, p2, k3), `rotation`
// (Rodrigues), `translation`; then [metadata].
//
// The paper's radial model is stored in one extra key per camera, `radial_xy = [k1x, k2x, k1y,
// k2y]`, which aniposelib ignores; when present it is the camera's model, and `distortions`
// holds its nearest OpenCV equivalent (the mean of the x and y coefficients) for aniposelib.
//
// The camera id is `name` when that is an integer (DeepFly3D, df3d), else the N of cam_N
// (aniposelib names cameras "A", "B", ...).
#pragma once

#include <filesystem>

#include "df3d/geometry/camera.h"
#include "df3d/geometry/rig.h"

namespace df3d {

// Throws InputError naming the file and key for a malformed file, a fisheye camera, an
// unsupported distortion, a non-pinhole matrix or a repeated camera id.
CameraGroup ReadCalibration(const std::filesystem::path& path);
CameraGroup ParseCalibration(const std::string& text, const std::string& origin);

// Writes atomically; doubles are written so that they read back exactly.
void WriteCalibration(const std::filesystem::path& path, const CameraGroup& group);
std::string FormatCalibration(const CameraGroup& group);

// Throws InputError naming `origin` and the camera if a camera of the rig is missing from
// the calibration or its image size differs from the rig's.
void CheckCalibrationCoversRig(const CameraGroup& group, const Rig& rig, const std::string& origin);

// The calibration's cameras in the rig's order; InputError naming `origin` and the camera if one
// of the rig's is missing.
CameraGroup InRigOrder(const CameraGroup& group, const Rig& rig, const std::string& origin);

}  // namespace df3d
