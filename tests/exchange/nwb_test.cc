// NWB export: a synthetic experiment written out and read back with the HDF5 library, as pynwb
// and ndx-pose would find it; bad input named, and no file left half-written.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <utime.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "df3d/embed/joint_angles.h"
#include "df3d/exchange/nwb.h"
#include "df3d/io/angles.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"
#include "df3d/util/error.h"
#include "df3d/util/version.h"
#include "fly_rig.h"
#include "input_error.h"
#include "testing.h"

namespace df3d::exchange {
namespace {

namespace fs = std::filesystem;
constexpr const char* kPose3d = "/processing/behavior/PoseEstimation3D";

// --- reading the file back --------------------------------------------------------------------

class File {
 public:
  explicit File(const fs::path& path) : id_(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {}
  ~File() {
    if (id_ >= 0) H5Fclose(id_);
  }
  hid_t id() const { return id_; }
  bool Has(const std::string& path) const {
    return H5Lexists(id_, path.c_str(), H5P_DEFAULT) > 0 &&
           H5Oexists_by_name(id_, path.c_str(), H5P_DEFAULT) > 0;
  }

 private:
  hid_t id_;
};

// A variable-length UTF-8 string (what h5py writes for a Python str), or "(not text)".
std::string TextOf(hid_t object, hid_t type, bool attribute) {
  if (H5Tget_class(type) != H5T_STRING || H5Tis_variable_str(type) <= 0 ||
      H5Tget_cset(type) != H5T_CSET_UTF8) {
    return "(not text)";
  }
  char* text = nullptr;
  const herr_t read =
      attribute ? H5Aread(object, type, &text) : H5Dread(object, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text);
  std::string value = read >= 0 && text ? text : "(unreadable)";
  H5free_memory(text);
  return value;
}

std::string Attribute(const File& f, const std::string& object, const char* name) {
  if (H5Aexists_by_name(f.id(), object.c_str(), name, H5P_DEFAULT) <= 0) return "(none)";
  const hid_t a = H5Aopen_by_name(f.id(), object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  std::string value = TextOf(a, type, true);
  H5Tclose(type);
  H5Aclose(a);
  return value;
}

double NumberAttribute(const File& f, const std::string& object, const char* name) {
  double value = std::nan("");
  const hid_t a = H5Aopen_by_name(f.id(), object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) H5Aread(a, H5T_NATIVE_DOUBLE, &value);
  H5Aclose(a);
  return value;
}

std::string Text(const File& f, const std::string& path) {
  const hid_t d = H5Dopen2(f.id(), path.c_str(), H5P_DEFAULT);
  if (d < 0) return "(none)";
  const hid_t type = H5Dget_type(d);
  std::string value = TextOf(d, type, false);
  H5Tclose(type);
  H5Dclose(d);
  return value;
}

std::vector<std::string> Texts(const File& f, const std::string& path) {
  const hid_t d = H5Dopen2(f.id(), path.c_str(), H5P_DEFAULT);
  const hid_t type = H5Dget_type(d), space = H5Dget_space(d);
  std::vector<char*> texts(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  std::vector<std::string> values;
  if (H5Tis_variable_str(type) > 0 && H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data()) >= 0) {
    for (char* t : texts) values.emplace_back(t);
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, texts.data());
  }
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(d);
  return values;
}

// Values as doubles (C order) and the shape; the stored class and size in `type`, e.g. "float4".
std::vector<double> Numbers(const File& f, const std::string& path, std::vector<hsize_t>* shape = nullptr,
                            std::string* type_name = nullptr) {
  const hid_t d = H5Dopen2(f.id(), path.c_str(), H5P_DEFAULT);
  if (d < 0) return {};
  const hid_t space = H5Dget_space(d), type = H5Dget_type(d);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  std::vector<double> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  if (!values.empty()) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  if (shape) *shape = dims;
  if (type_name) {
    const H5T_class_t c = H5Tget_class(type);
    *type_name = (c == H5T_FLOAT     ? "float"
                  : c == H5T_INTEGER ? (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int")
                                     : "other") +
                 std::to_string(H5Tget_size(type));
  }
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(d);
  return values;
}

// The links of `group`, and whether each is a hard link (an object of its own) or a soft one.
std::vector<std::pair<std::string, bool>> Links(const File& f, const std::string& group) {
  std::vector<std::pair<std::string, bool>> links;
  H5Literate_by_name(
      f.id(), group.c_str(), H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t* info, void* data) -> herr_t {
        static_cast<std::vector<std::pair<std::string, bool>>*>(data)->emplace_back(
            name, info->type == H5L_TYPE_HARD);
        return 0;
      },
      &links, H5P_DEFAULT);
  return links;
}

std::vector<std::string> Children(const File& f, const std::string& group) {
  std::vector<std::string> names;
  for (const auto& [name, hard] : Links(f, group)) names.push_back(name);
  return names;
}

// Every object below `group` (itself included) that has a neurodata_type: path -> object_id.
void CollectObjectIds(const File& f, const std::string& group, std::map<std::string, std::string>* ids) {
  if (Attribute(f, group, "neurodata_type") != "(none)") (*ids)[group] = Attribute(f, group, "object_id");
  for (const auto& [name, hard] : Links(f, group)) {
    if (!hard) continue;
    const std::string path = (group == "/" ? "" : group) + "/" + name;
    const hid_t object = H5Oopen(f.id(), path.c_str(), H5P_DEFAULT);
    const bool is_group = H5Iget_type(object) == H5I_GROUP;
    H5Oclose(object);
    if (is_group) {
      CollectObjectIds(f, path, ids);
    } else if (Attribute(f, path, "neurodata_type") != "(none)") {
      (*ids)[path] = Attribute(f, path, "object_id");
    }
  }
}

// --- a synthetic experiment ---------------------------------------------------------------------

struct Synthetic {
  Points3D points;
  std::vector<Detection2D> detections;
  Angles angles;
};

// points3d.csv, points2d_corrected.csv and angles.csv of `fnum`, with gaps (NaN) here and there.
Synthetic MakeExperiment(const fs::path& e, const std::vector<int>& fnum) {
  const RigSetup& setup = testing::FlyRig();
  const int frames = static_cast<int>(fnum.size()), joints = setup.skeleton.num_joints();
  Synthetic s;
  s.points = Points3D::Unknown(frames, joints);
  s.points.fnum = fnum;
  for (int row = 0; row < frames; ++row) {
    for (int j = 0; j < joints; ++j) {
      if ((row + j) % 7 == 3) continue;  // not triangulated
      s.points.SetPosition(row, j, {0.1 * j + row, -0.25 * j, 1.5 + 0.013 * row});
      s.points.error(row, j) = 1.0;
      s.points.score(row, j) = 0.5 + 0.01 * j;
      s.points.ncams(row, j) = 3;
    }
  }
  WritePoints3D(e / "df3d/pose3d/points3d.csv", s.points, setup.skeleton);
  for (int c = 0; c < setup.rig.num_cameras(); ++c) {
    for (int row = 0; row < frames; ++row) {
      for (int j = 0; j < joints; ++j) {
        if (!setup.visible(c, j) || (row + j + c) % 5 == 0) continue;
        s.detections.push_back({fnum[row], setup.rig.cameras[c].id, j, 100.5 + row + j, 200.25 + c, 0.9});
      }
    }
  }
  WritePoints2D(e / "df3d/pose3d/points2d_corrected.csv", s.detections, setup.skeleton);
  s.angles.names = JointAngleNames();
  s.angles.fnum = fnum;
  s.angles.values.resize(frames, static_cast<Eigen::Index>(s.angles.names.size()));
  for (int row = 0; row < frames; ++row) {
    for (Eigen::Index a = 0; a < s.angles.values.cols(); ++a) s.angles.values(row, a) = 10.0 * row - 0.5 * a;
  }
  s.angles.values(1, 2) = std::nan("");
  WriteAngles(e / "df3d/angles/angles.csv", s.angles);
  return s;
}

int CountEntries(const fs::path& dir) {
  if (!fs::exists(dir)) return 0;
  int n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

// --- the tests ----------------------------------------------------------------------------------

TEST(Nwb, RootHoldsWhatNwbRequires) {
  testing::TempDir dir;
  MakeExperiment(dir / "fly", {0, 1, 2, 3, 4});
  testing::WriteFile(dir / "fly/capture.json", R"({"started_at": "2026-03-01T09:30:00.250+01:00"})");
  const fs::path file = ExportNwb(dir / "fly", dir / "out", "fly", testing::FlyRig());
  EXPECT_EQ(file, dir / "out/fly.nwb");
  EXPECT_EQ(CountEntries(dir / "out"), 1) << "no temporary file is left behind";
  const File f(file);
  ASSERT_GE(f.id(), 0);
  EXPECT_EQ(Attribute(f, "/", "namespace"), "core");
  EXPECT_EQ(Attribute(f, "/", "neurodata_type"), "NWBFile");
  EXPECT_EQ(Attribute(f, "/", "nwb_version"), "2.6.0");
  EXPECT_EQ(Text(f, "/session_start_time"), "2026-03-01T09:30:00.250+01:00");
  EXPECT_EQ(Text(f, "/timestamps_reference_time"), "2026-03-01T09:30:00.250+01:00");
  EXPECT_EQ(Text(f, "/identifier").size(), 36u);
  EXPECT_NE(Text(f, "/session_description").find("fly: 3D pose of 38 joints"), std::string::npos)
      << Text(f, "/session_description");
  const std::vector<std::string> created = Texts(f, "/file_create_date");
  ASSERT_EQ(created.size(), 1u);
  EXPECT_EQ(created[0].size(), 20u) << created[0] << ": ISO 8601 in UTC";
  for (const char* group : {"/acquisition", "/analysis", "/processing", "/stimulus/presentation",
                            "/stimulus/templates", "/general/devices"}) {
    EXPECT_TRUE(f.Has(group)) << group;
  }
  EXPECT_EQ(Children(f, "/general/devices").size(), 7u);
  EXPECT_EQ(Attribute(f, "/general/devices/camera_3", "neurodata_type"), "Device");
  EXPECT_EQ(Attribute(f, "/processing/behavior", "neurodata_type"), "ProcessingModule");
  EXPECT_NE(Attribute(f, "/processing/behavior", "description"), "(none)");

  // Every typed object has an object_id of its own, a UUID4: the file, 7 devices, the module, the 3D
  // group and its 38 series, a 2D group per camera with a series per joint it sees, the angles.
  std::map<std::string, std::string> ids;
  CollectObjectIds(f, "/", &ids);
  std::size_t typed = 1 + 7 + 1 + 1 + 38 + 1 + 34;
  for (int c = 0; c < 7; ++c) typed += 1 + testing::FlyRig().visible.row(c).count();
  EXPECT_EQ(ids.size(), typed);
  std::set<std::string> unique;
  for (const auto& [path, id] : ids) {
    EXPECT_EQ(id.size(), 36u) << path;
    EXPECT_EQ(id[14], '4') << path << ": " << id;
    unique.insert(id);
  }
  EXPECT_EQ(unique.size(), ids.size());
}

TEST(Nwb, PoseEstimation3dHoldsEveryJointAsPointsCsv) {
  testing::TempDir dir;
  MakeExperiment(dir / "fly", {0, 1, 2, 3, 4});
  const File f(ExportNwb(dir / "fly", dir / "out", "fly", testing::FlyRig()));
  const Skeleton& skeleton = testing::FlyRig().skeleton;
  const Points3D csv = ReadPoints3D(dir / "fly/df3d/pose3d/points3d.csv", skeleton);
  int missing = 0;
  EXPECT_EQ(Attribute(f, kPose3d, "namespace"), "ndx-pose");
  EXPECT_EQ(Attribute(f, kPose3d, "neurodata_type"), "PoseEstimation");
  EXPECT_EQ(Text(f, std::string(kPose3d) + "/source_software"), "df3d");
  EXPECT_EQ(Attribute(f, std::string(kPose3d) + "/source_software", "version"), Version());
  EXPECT_EQ(Texts(f, std::string(kPose3d) + "/nodes"), skeleton.joint_names());
  std::vector<hsize_t> shape;
  std::string type;
  const std::vector<double> edges = Numbers(f, std::string(kPose3d) + "/edges", &shape, &type);
  EXPECT_EQ(type, "uint1");
  ASSERT_EQ(shape, (std::vector<hsize_t>{skeleton.bones().size(), 2}));
  EXPECT_EQ(edges[0], skeleton.bones()[0].first);
  EXPECT_EQ(edges[1], skeleton.bones()[0].second);
  // The cameras are links to the devices.
  for (int c = 0; c < 7; ++c) {
    const std::string link = fmt::format("{}/camera_{}", kPose3d, c);
    EXPECT_EQ(Attribute(f, link, "neurodata_type"), "Device") << link;
  }
  int series = 0;
  for (const std::string& name : Children(f, kPose3d)) {
    series += Attribute(f, std::string(kPose3d) + "/" + name, "neurodata_type") == "PoseEstimationSeries";
  }
  EXPECT_EQ(series, 38);

  for (const int j : {0, 5, 37}) {
    const std::string path = std::string(kPose3d) + "/" + skeleton.joint_name(j);
    const std::vector<double> data = Numbers(f, path + "/data", &shape, &type);
    EXPECT_EQ(type, "float4");
    ASSERT_EQ(shape, (std::vector<hsize_t>{5, 3}));
    const std::vector<double> confidence = Numbers(f, path + "/confidence");
    for (int row = 0; row < 5; ++row) {
      const Eigen::Vector3d p = csv.Position(row, j);
      for (int k = 0; k < 3; ++k) {
        if (std::isnan(p[k])) {
          EXPECT_TRUE(std::isnan(data[3 * row + k])) << path << " row " << row << ": NaN stays NaN";
          ++missing;
        } else {
          EXPECT_FLOAT_EQ(data[3 * row + k], p[k]) << path << " row " << row;
        }
      }
      if (std::isnan(csv.score(row, j))) {
        EXPECT_TRUE(std::isnan(confidence[row]));
      } else {
        EXPECT_FLOAT_EQ(confidence[row], csv.score(row, j));
      }
    }
    EXPECT_EQ(Attribute(f, path + "/data", "unit"), "meters");
    EXPECT_FLOAT_EQ(NumberAttribute(f, path + "/data", "conversion"), 0.001);
    EXPECT_EQ(NumberAttribute(f, path + "/data", "resolution"), -1.0);
    EXPECT_EQ(NumberAttribute(f, path + "/data", "offset"), 0.0);
    EXPECT_EQ(Numbers(f, path + "/starting_time"), std::vector<double>{0.0});
    EXPECT_EQ(NumberAttribute(f, path + "/starting_time", "rate"), 100.0);
    EXPECT_EQ(Attribute(f, path + "/starting_time", "unit"), "seconds");
    EXPECT_NE(Text(f, path + "/reference_frame").find("millimetres"), std::string::npos);
    EXPECT_NE(Attribute(f, path + "/confidence", "definition"), "(none)");
  }
  EXPECT_EQ(missing, 6) << "MakeExperiment leaves joints 0 and 37 out in one frame each";
}

TEST(Nwb, PoseEstimation2dPerCameraAndJointAngles) {
  testing::TempDir dir;
  const Synthetic s = MakeExperiment(dir / "fly", {0, 1, 2, 3, 4});
  const File f(ExportNwb(dir / "fly", dir / "out", "fly", testing::FlyRig()));
  const RigSetup& setup = testing::FlyRig();
  for (int c = 0; c < 7; ++c) {
    const std::string group = fmt::format("/processing/behavior/PoseEstimation2D_camera_{}", c);
    EXPECT_EQ(Attribute(f, group, "neurodata_type"), "PoseEstimation") << group;
    EXPECT_EQ(Attribute(f, group + fmt::format("/camera_{}", c), "neurodata_type"), "Device");
    int visible = 0;
    for (int j = 0; j < 38; ++j) visible += setup.visible(c, j);
    EXPECT_EQ(Texts(f, group + "/nodes").size(), static_cast<std::size_t>(visible)) << group;
  }
  // Camera 3 sees both sides' front legs; each detection is where points2d_corrected.csv has it.
  int checked = 0;
  for (const Detection2D& d : s.detections) {
    if (d.camera != 3) continue;
    const std::string path =
        "/processing/behavior/PoseEstimation2D_camera_3/" + setup.skeleton.joint_name(d.joint);
    std::vector<hsize_t> shape;
    const std::vector<double> data = Numbers(f, path + "/data", &shape);
    ASSERT_EQ(shape, (std::vector<hsize_t>{5, 2})) << path;
    EXPECT_FLOAT_EQ(data[2 * d.frame], d.x);
    EXPECT_FLOAT_EQ(data[2 * d.frame + 1], d.y);
    EXPECT_FLOAT_EQ(Numbers(f, path + "/confidence")[d.frame], d.score);
    EXPECT_EQ(Attribute(f, path + "/data", "unit"), "pixels");
    ++checked;
  }
  EXPECT_GT(checked, 10);
  // A joint camera 3 sees, in a frame where it has no detection: NaN.
  const int j = setup.skeleton.JointIndex("RF_femur_tibia");
  ASSERT_TRUE(setup.visible(3, j));
  ASSERT_EQ((0 + j + 3) % 5, 0) << "MakeExperiment leaves it out at frame 0";
  EXPECT_TRUE(
      std::isnan(Numbers(f, "/processing/behavior/PoseEstimation2D_camera_3/RF_femur_tibia/data")[0]));

  const std::string angles = "/processing/behavior/JointAngles";
  EXPECT_EQ(Attribute(f, angles, "neurodata_type"), "BehavioralTimeSeries");
  ASSERT_EQ(Children(f, angles).size(), 34u);
  const std::string series = angles + "/" + s.angles.names[2];
  EXPECT_EQ(Attribute(f, series, "neurodata_type"), "TimeSeries");
  EXPECT_EQ(Attribute(f, series + "/data", "unit"), "degrees");
  const std::vector<double> values = Numbers(f, series + "/data");
  ASSERT_EQ(values.size(), 5u);
  EXPECT_FLOAT_EQ(values[3], s.angles.values(3, 2));
  EXPECT_TRUE(std::isnan(values[1]));
}

TEST(Nwb, FramesWithGapsAreTimestampedAndTheStartIsTheImagesTime) {
  testing::TempDir dir;
  MakeExperiment(dir / "fly", {2, 3, 5});
  fs::create_directories(dir / "fly/images");
  const utimbuf times{1577934245, 1577934245};  // 2020-01-02T03:04:05Z
  ASSERT_EQ(::utime((dir / "fly/images").c_str(), &times), 0);
  const File f(ExportNwb(dir / "fly", dir / "out", "fly", testing::FlyRig()));
  EXPECT_EQ(Text(f, "/session_start_time"), "2020-01-02T03:04:05Z");
  const std::string series = std::string(kPose3d) + "/R_antenna";
  EXPECT_FALSE(f.Has(series + "/starting_time"));
  EXPECT_EQ(Numbers(f, series + "/timestamps"), (std::vector<double>{0.02, 0.03, 0.05}));
  EXPECT_EQ(Attribute(f, series + "/timestamps", "unit"), "seconds");
}

TEST(Nwb, BadInputIsNamedAndLeavesNoFile) {
  testing::TempDir dir;
  const fs::path e = dir / "fly", out = dir / "out";
  fs::create_directories(e / "df3d");
  EXPECT_NE(testing::InputErrorOf([&] {
              ExportNwb(e, out, "fly", testing::FlyRig());
            }).find((e / "df3d/pose3d/points3d.csv").string() + ": no such file"),
            std::string::npos);
  EXPECT_EQ(CountEntries(out), 0);

  Synthetic s = MakeExperiment(e, {0, 1, 2});
  s.angles.fnum = {0, 1, 3};
  WriteAngles(e / "df3d/angles/angles.csv", s.angles);
  const std::string angles = testing::InputErrorOf([&] { ExportNwb(e, out, "fly", testing::FlyRig()); });
  EXPECT_NE(angles.find("angles.csv: 3 frames, 0..3; expected the frames of"), std::string::npos) << angles;
  EXPECT_EQ(CountEntries(out), 0);
  fs::remove(e / "df3d/angles/angles.csv");

  testing::WriteFile(e / "capture.json", R"({"started_at": "yesterday"})");
  EXPECT_NE(testing::InputErrorOf([&] {
              ExportNwb(e, out, "fly", testing::FlyRig());
            }).find("capture.json: started_at is"),
            std::string::npos);
  fs::remove(e / "capture.json");

  // A failure while writing (a joint name HDF5 cannot take) removes the partial file.
  const Skeleton& fly = testing::FlyRig().skeleton;
  std::vector<std::string> joints = fly.joint_names();
  joints[4] = "RF/tip";
  RigSetup odd = testing::FlyRig();
  odd.skeleton = Skeleton("odd", joints, fly.limbs(), {}, {"R", "L"});
  WritePoints3D(e / "df3d/pose3d/points3d.csv", s.points, odd.skeleton);
  fs::remove(e / "df3d/pose3d/points2d_corrected.csv");
  const std::string odd_error = testing::InputErrorOf([&] { ExportNwb(e, out, "fly", odd); });
  EXPECT_NE(odd_error.find("'RF/tip' cannot name an NWB object"), std::string::npos) << odd_error;
  EXPECT_EQ(CountEntries(out), 0) << "the partial file is removed";
}

TEST(Nwb, OpensInH5py) {
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "no python3-h5py";
  testing::TempDir dir;
  MakeExperiment(dir / "fly", {0, 1, 2, 3, 4});
  const fs::path file = ExportNwb(dir / "fly", dir / "out", "fly", testing::FlyRig());
  const std::string check =
      "/usr/bin/python3 -c \"import h5py,sys,math; f=h5py.File(sys.argv[1],'r'); "
      "assert f.attrs['neurodata_type']=='NWBFile' and f.attrs['namespace']=='core'; "
      "p=f['processing/behavior/PoseEstimation3D']; "
      "assert p.attrs['neurodata_type']=='PoseEstimation' and len(p['nodes'])==38; "
      "d=p['RF_body_coxa/data']; assert d.shape==(5,3) and d.dtype=='float32'; "
      "assert p['camera_0'].attrs['neurodata_type']=='Device'; "
      "assert f['session_start_time'][()].decode()[:4].isdigit(); "
      "assert math.isnan(f['processing/behavior/JointAngles'][sys.argv[2]]['data'][1])\" " +
      file.string() + " " + JointAngleNames()[2];
  EXPECT_EQ(std::system(check.c_str()), 0);
}

}  // namespace
}  // namespace df3d::exchange
