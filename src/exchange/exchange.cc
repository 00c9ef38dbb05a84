#include "df3d/exchange/exchange.h"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "df3d/exchange/dlc.h"
#include "df3d/io/csv.h"
#include "df3d/io/manifest.h"
#include "df3d/io/npy.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d::exchange {
namespace fs = std::filesystem;

void WriteImportedPose2d(const fs::path& experiment, std::vector<Detection2D> detections, int frames,
                         const RigSetup& setup, const std::vector<std::string>& sources,
                         const std::string& format) {
  const auto start = std::chrono::steady_clock::now();
  const int cameras = static_cast<int>(setup.rig.cameras.size()), joints = setup.skeleton.num_joints();
  std::vector<float> candidates(static_cast<std::size_t>(cameras) * frames * joints * 3,
                                std::numeric_limits<float>::quiet_NaN());
  for (const Detection2D& d : detections) {
    const int c = setup.rig.CameraIndex(d.camera);
    if (c < 0) ThrowInputError("{}: camera {} is not one of rig {}'s", format, d.camera, setup.rig.name);
    if (d.frame < 0 || d.frame >= frames) {
      ThrowInputError("{}: camera {} has frame {}, the experiment has frames 0..{}", format, d.camera,
                      d.frame, frames - 1);
    }
    float* p = candidates.data() + ((static_cast<std::size_t>(c) * frames + d.frame) * joints + d.joint) * 3;
    p[0] = static_cast<float>(d.x);
    p[1] = static_cast<float>(d.y);
    p[2] = static_cast<float>(d.score);
  }
  const fs::path dir = experiment / "df3d" / "pose2d";
  fs::create_directories(dir);
  WriteNpy(dir / "candidates.npy",
           {static_cast<std::size_t>(cameras), static_cast<std::size_t>(frames),
            static_cast<std::size_t>(joints), 1, 3},
           candidates.data());
  WritePoints2D(dir / "points2d.csv", std::move(detections), setup.skeleton);
  RecordStage(experiment, "pose2d", sources, {{"imported", "\"" + format + "\""}},
              {"df3d/pose2d/candidates.npy", "df3d/pose2d/points2d.csv"},
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

Points3D ReadResultPoints3D(const fs::path& experiment, const Skeleton& skeleton) {
  const fs::path path = experiment / "df3d" / "pose3d" / "points3d.csv";
  if (!fs::exists(path)) ThrowInputError("{}: no such file (run `df3d correct` first)", path.string());
  return ReadPoints3D(path, skeleton);
}

fs::path BestPoints2dPath(const fs::path& experiment) {
  for (const char* candidate : {"pose3d/points2d_corrected.csv", "pose2d/points2d.csv"}) {
    const fs::path path = experiment / "df3d" / candidate;
    if (fs::exists(path)) return path;
  }
  return {};
}

std::vector<fs::path> ExportAnipose(const fs::path& experiment, const fs::path& out, const std::string& trial,
                                    const RigSetup& setup) {
  const fs::path dir = experiment / "df3d";
  const fs::path calibration = dir / "calibration" / "calibration.toml";
  const Points3D points = ReadResultPoints3D(experiment, setup.skeleton);
  if (!fs::exists(calibration))
    ThrowInputError("{}: no such file (run `df3d calibrate` first)", calibration.string());
  std::vector<fs::path> written;
  fs::create_directories(out / "pose-3d");
  const fs::path pose = out / "pose-3d" / (trial + ".csv");
  WriteFileAtomically(pose, [&](std::ostream& o) {
    for (int j = 0; j < points.num_joints(); ++j) {
      const std::string& n = setup.skeleton.joint_name(j);
      o << n << "_x," << n << "_y," << n << "_z," << n << "_error," << n << "_ncams," << n << "_score,";
    }
    // Anipose's alignment of the pose: df3d leaves the world frame as calibrated (identity).
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) o << "M_" << r << c << ",";
    }
    o << "center_0,center_1,center_2,fnum\n";
    for (int f = 0; f < points.num_frames(); ++f) {
      for (int j = 0; j < points.num_joints(); ++j) {
        o << FormatDouble(points.x(f, j)) << ',' << FormatDouble(points.y(f, j)) << ','
          << FormatDouble(points.z(f, j)) << ',' << FormatDouble(points.error(f, j)) << ','
          << points.ncams(f, j) << ',' << FormatDouble(points.score(f, j)) << ',';
      }
      o << "1,0,0,0,1,0,0,0,1,0,0,0," << points.fnum[f] << '\n';
    }
  });
  written.push_back(pose);
  fs::create_directories(out / "calibration");
  WriteTextFileAtomically(out / "calibration" / "calibration.toml", ReadTextFile(calibration));
  written.push_back(out / "calibration" / "calibration.toml");
  if (fs::exists(dir / "angles" / "angles.csv")) {
    fs::create_directories(out / "angles");
    WriteTextFileAtomically(out / "angles" / (trial + ".csv"), ReadTextFile(dir / "angles" / "angles.csv"));
    written.push_back(out / "angles" / (trial + ".csv"));
  }
  return written;
}

std::vector<fs::path> ExportDlc(const fs::path& experiment, const fs::path& out, const RigSetup& setup) {
  const fs::path source = BestPoints2dPath(experiment);
  if (source.empty()) ThrowInputError("{}: no 2D detections (run `df3d pose2d` first)", experiment.string());
  Points2DReadOptions read;
  read.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadPoints2D(source, setup.skeleton, read);
  int frames = 0;
  for (const Detection2D& d : detections) frames = std::max(frames, d.frame + 1);
  fs::create_directories(out);
  std::vector<fs::path> written;
  for (const RigCamera& camera : setup.rig.cameras) {
    const fs::path file = out / fmt::format("camera_{}DLC_df3d.csv", camera.id);
    WriteDlcCsv(file, detections, camera.id, frames, setup.skeleton);
    written.push_back(file);
  }
  return written;
}

}  // namespace df3d::exchange
