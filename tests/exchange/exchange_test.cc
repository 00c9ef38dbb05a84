// Other tools' files: DeepLabCut CSVs written and read back, SLEAP analysis files as SLEAP
// writes them (transposed), Anipose's pose-3d layout, and bad files named.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <fstream>

#include "df3d/exchange/dlc.h"
#include "df3d/exchange/exchange.h"
#include "df3d/exchange/sleap.h"
#include "df3d/io/config_files.h"
#include "df3d/io/npy.h"
#include "df3d/io/points3d.h"
#include "df3d/util/error.h"
#include "fly_rig.h"
#include "input_error.h"
#include "testing.h"

namespace df3d::exchange {
namespace {

namespace fs = std::filesystem;

std::vector<Detection2D> SomeDetections(int camera, int frames) {
  std::vector<Detection2D> d;
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < testing::FlyRig().skeleton.num_joints(); j += 3) {
      if ((f + j) % 5 == 0) continue;  // not seen
      d.push_back({f, camera, j, 100.25 + f + j, 200.5 - j, 0.01 * (j % 100)});
    }
  }
  return d;
}

TEST(Dlc, CsvRoundTripAndCameraFromTheName) {
  testing::TempDir dir;
  const auto detections = SomeDetections(4, 6);
  WriteDlcCsv(dir / "camera_4DLC_df3d.csv", detections, 4, 6, testing::FlyRig().skeleton);
  const auto read = ReadDlcCsv(dir / "camera_4DLC_df3d.csv", 4, testing::FlyRig().skeleton);
  ASSERT_EQ(read.size(), detections.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    EXPECT_EQ(read[i].frame, detections[i].frame);
    EXPECT_EQ(read[i].joint, detections[i].joint);
    EXPECT_DOUBLE_EQ(read[i].x, detections[i].x);
    EXPECT_DOUBLE_EQ(read[i].y, detections[i].y);
    EXPECT_DOUBLE_EQ(read[i].score, detections[i].score);
  }
  EXPECT_EQ(CameraIdFromFileName("camera_4DLC_df3d.csv"), 4);
  EXPECT_EQ(CameraIdFromFileName("/data/fly1-cam12.csv"), 12);
  EXPECT_EQ(CameraIdFromFileName("Cam_3DLC_resnet50_flyOct1shuffle1_100000.csv"), 3);
  EXPECT_EQ(CameraIdFromFileName("side.csv"), -1);
}

TEST(Dlc, BadFilesAreNamed) {
  testing::TempDir dir;
  testing::WriteFile(dir / "a.csv",
                     "scorer,me,me,me\nbodyparts,thorax,thorax,thorax\ncoords,x,y,likelihood\n0,1,2,0.9\n");
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadDlcCsv(dir / "a.csv", 0, testing::FlyRig().skeleton);
            }).find("a.csv: body part 'thorax' is not a joint of skeleton"),
            std::string::npos);
  testing::WriteFile(dir / "b.csv", "frame,camera\n0,1\n");
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadDlcCsv(dir / "b.csv", 0, testing::FlyRig().skeleton);
            }).find("expected DeepLabCut's header"),
            std::string::npos);
  testing::WriteFile(
      dir / "c.csv",
      "scorer,me,me,me,me,me,me\nindividuals,fly1,fly1,fly1,fly2,fly2,fly2\n"
      "bodyparts,RF_body_coxa,RF_body_coxa,RF_body_coxa,RF_body_coxa,RF_body_coxa,RF_body_coxa\n"
      "coords,x,y,likelihood,x,y,likelihood\n0,1,2,0.9,3,4,0.8\n");
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadDlcCsv(dir / "c.csv", 0, testing::FlyRig().skeleton);
            }).find("2 individuals"),
            std::string::npos);
  testing::WriteFile(
      dir / "d.csv",
      "scorer,me,me,me\nbodyparts,RF_body_coxa,RF_body_coxa,RF_body_coxa\ncoords,x,y,likelihood\n"
      "0,1,2,0.9\n1,one,2,0.9\n");
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadDlcCsv(dir / "d.csv", 0, testing::FlyRig().skeleton);
            }).find("d.csv:5: x of 'RF_body_coxa' is 'one'"),
            std::string::npos)
      << testing::InputErrorOf([&] { ReadDlcCsv(dir / "d.csv", 0, testing::FlyRig().skeleton); });
}

// A SLEAP analysis file as SLEAP writes it: arrays transposed, names as fixed-length strings.
void WriteSleap(const fs::path& path, const std::vector<std::string>& nodes, int tracks, int frames,
                const std::vector<double>& xy, const std::vector<double>& scores) {
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t track_dims[4] = {static_cast<hsize_t>(tracks), 2, nodes.size(), static_cast<hsize_t>(frames)};
  hid_t space = H5Screate_simple(4, track_dims, nullptr);
  hid_t set = H5Dcreate2(file, "tracks", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xy.data());
  H5Dclose(set);
  H5Sclose(space);
  const hsize_t score_dims[3] = {static_cast<hsize_t>(tracks), nodes.size(), static_cast<hsize_t>(frames)};
  space = H5Screate_simple(3, score_dims, nullptr);
  set = H5Dcreate2(file, "point_scores", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, scores.data());
  H5Dclose(set);
  H5Sclose(space);
  const std::size_t width = 20;
  std::string names(nodes.size() * width, '\0');
  for (std::size_t n = 0; n < nodes.size(); ++n) names.replace(n * width, nodes[n].size(), nodes[n]);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, width);
  const hsize_t name_dims[1] = {nodes.size()};
  space = H5Screate_simple(1, name_dims, nullptr);
  set = H5Dcreate2(file, "node_names", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, names.data());
  H5Dclose(set);
  H5Sclose(space);
  H5Tclose(type);
  H5Fclose(file);
}

TEST(Sleap, ReadsTheTransposedTracksOfOneTrack) {
  testing::TempDir dir;
  const std::vector<std::string> nodes = {"RF_tarsus_tip", "R_antenna"};
  const int tracks = 2, frames = 3;
  std::vector<double> xy(tracks * 2 * nodes.size() * frames), scores(tracks * nodes.size() * frames);
  const auto at = [&](int t, int c, int n, int f) { return ((t * 2 + c) * 2 + n) * frames + f; };
  for (int t = 0; t < tracks; ++t) {
    for (int n = 0; n < 2; ++n) {
      for (int f = 0; f < frames; ++f) {
        xy[at(t, 0, n, f)] = 1000 * t + 100 * n + f;
        xy[at(t, 1, n, f)] = 5000 + 1000 * t + 100 * n + f;
        scores[(t * 2 + n) * frames + f] = 0.1 * (f + 1);
      }
    }
  }
  xy[at(1, 0, 1, 2)] = std::nan("");  // track 1 lost the antenna in frame 2
  WriteSleap(dir / "cam2.analysis.h5", nodes, tracks, frames, xy, scores);
  const auto first = ReadSleapAnalysis(dir / "cam2.analysis.h5", 2, testing::FlyRig().skeleton);
  ASSERT_EQ(first.size(), 6u);
  EXPECT_EQ(first[1].joint, testing::FlyRig().skeleton.JointIndex("R_antenna"));
  EXPECT_EQ(first[1].frame, 0);
  EXPECT_DOUBLE_EQ(first[1].x, 100);
  EXPECT_DOUBLE_EQ(first[1].y, 5100);
  EXPECT_DOUBLE_EQ(first[5].score, 0.3);
  const auto second = ReadSleapAnalysis(dir / "cam2.analysis.h5", 2, testing::FlyRig().skeleton, 1);
  ASSERT_EQ(second.size(), 5u);
  EXPECT_DOUBLE_EQ(second[0].x, 1000);
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadSleapAnalysis(dir / "cam2.analysis.h5", 2, testing::FlyRig().skeleton, 2);
            }).find("no track 2 (2 tracks)"),
            std::string::npos);
  WriteSleap(dir / "other.h5", {"thorax", "R_antenna"}, 1, 1, std::vector<double>(4, 1.0), {1, 1});
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadSleapAnalysis(dir / "other.h5", 0, testing::FlyRig().skeleton);
            }).find("node 'thorax'"),
            std::string::npos);
  testing::WriteFile(dir / "not.h5", "text");
  EXPECT_NE(testing::InputErrorOf([&] {
              ReadSleapAnalysis(dir / "not.h5", 0, testing::FlyRig().skeleton);
            }).find("not an HDF5 file"),
            std::string::npos);
}

TEST(Import, DetectionsBecomeThePose2dStage) {
  testing::TempDir dir;
  const fs::path e = dir / "exp";
  std::vector<Detection2D> detections = SomeDetections(0, 5), more = SomeDetections(6, 5);
  detections.insert(detections.end(), more.begin(), more.end());
  WriteImportedPose2d(e, detections, 8, testing::FlyRig(), {"a.csv", "b.csv"}, "dlc");
  const NpyArray candidates = ReadNpy(e / "df3d/pose2d/candidates.npy");
  EXPECT_EQ(candidates.shape, (std::vector<std::size_t>{7, 8, 38, 1, 3}));
  EXPECT_TRUE(fs::exists(e / "df3d/pose2d/points2d.csv"));
  EXPECT_TRUE(fs::exists(e / "df3d/manifest.json"));
  detections.push_back({8, 0, 0, 1, 1, 1});
  EXPECT_NE(testing::InputErrorOf([&] {
              WriteImportedPose2d(e, detections, 8, testing::FlyRig(), {}, "dlc");
            }).find("camera 0 has frame 8, the experiment has frames 0..7"),
            std::string::npos);
}

}  // namespace
}  // namespace df3d::exchange
