#include "df3d/exchange/nwb.h"

#include <fmt/core.h>

#include <limits>
#include <optional>
#include <unordered_map>

#include "df3d/exchange/exchange.h"
#include "df3d/io/angles.h"
#include "df3d/io/manifest.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/version.h"
#include "h5_writer.h"
#include "nwb_session.h"

namespace df3d::exchange {
namespace fs = std::filesystem;
namespace {

constexpr const char* kCore = "core";
constexpr const char* kPose = "ndx-pose";
constexpr const char* kBehavior = "/processing/behavior";
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The results to write, their frames checked against those of points3d.csv.
struct Results {
  Points3D points;
  std::unordered_map<int, int> row_of_frame;  // fnum -> row of points
  fs::path points2d_path;                     // empty: no 2D detections
  std::vector<Detection2D> detections;
  std::optional<Angles> angles;
};

std::string DescribeFrames(const std::vector<int>& fnum) {
  if (fnum.empty()) return "no frames";
  return fmt::format("{} frames, {}..{}", fnum.size(), fnum.front(), fnum.back());
}

// An HDF5 object's name: no '/', not empty or ".".
const std::string& CheckName(const std::string& name, const std::string& origin) {
  if (name.empty() || name == "." || name.find('/') != std::string::npos) {
    ThrowInputError("{}: '{}' cannot name an NWB object (expected a name without '/')", origin, name);
  }
  return name;
}

Results ReadResults(const fs::path& experiment, const RigSetup& setup) {
  Results r;
  r.points = ReadResultPoints3D(experiment, setup.skeleton);
  const fs::path points3d = experiment / "df3d" / "pose3d" / "points3d.csv";
  if (r.points.num_frames() == 0)
    ThrowInputError("{}: no frames; expected one row per frame", points3d.string());
  for (int row = 0; row < r.points.num_frames(); ++row) {
    if (!r.row_of_frame.emplace(r.points.fnum[row], row).second) {
      ThrowInputError("{}: frame {} appears twice in fnum; expected one row per frame", points3d.string(),
                      r.points.fnum[row]);
    }
  }
  r.points2d_path = BestPoints2dPath(experiment);
  if (!r.points2d_path.empty()) {
    Points2DReadOptions read;
    read.rig = &setup.rig;
    r.detections = ReadPoints2D(r.points2d_path, setup.skeleton, read);
    for (const Detection2D& d : r.detections) {
      if (r.row_of_frame.count(d.frame) == 0) {
        ThrowInputError("{}: frame {} (camera {}) is not a frame of {} ({}); rerun `df3d correct`",
                        r.points2d_path.string(), d.frame, d.camera, points3d.string(),
                        DescribeFrames(r.points.fnum));
      }
    }
  }
  const fs::path angles = experiment / "df3d" / "angles" / "angles.csv";
  if (fs::exists(angles)) {
    r.angles = ReadAngles(angles);
    if (r.angles->fnum != r.points.fnum) {
      ThrowInputError("{}: {}; expected the frames of {} ({}): rerun `df3d angles`", angles.string(),
                      DescribeFrames(r.angles->fnum), points3d.string(), DescribeFrames(r.points.fnum));
    }
    for (const std::string& name : r.angles->names) CheckName(name, angles.string());
  }
  return r;
}

// When each row was taken, in seconds from session_start_time (frame 0).
struct Timing {
  double rate = 0.0;               // Hz
  double starting_time = 0.0;      // when the rows are consecutive frames
  std::vector<double> timestamps;  // otherwise, one per row
};

Timing TimingOf(const std::vector<int>& fnum, double fps) {
  Timing t;
  t.rate = fps;
  t.starting_time = fnum.front() / fps;
  for (std::size_t i = 1; i < fnum.size(); ++i) {
    if (fnum[i] != fnum[0] + static_cast<int>(i)) {
      for (const int f : fnum) t.timestamps.push_back(f / fps);
      break;
    }
  }
  return t;
}

// NWB's typed objects on an H5Writer: each with its namespace, type and an object_id of its own.
class NwbObjects {
 public:
  NwbObjects(H5Writer& h5, Timing timing) : h5_(h5), timing_(std::move(timing)) {}
  H5Writer& h5() { return h5_; }

  void TypeAttributes(const std::string& path, const char* ns, const char* type) {
    h5_.TextAttribute(path, "namespace", ns);
    h5_.TextAttribute(path, "neurodata_type", type);
    h5_.TextAttribute(path, "object_id", NewUuid4());
  }
  void Typed(const std::string& path, const char* ns, const char* type) {
    h5_.Group(path);
    TypeAttributes(path, ns, type);
  }

  // A TimeSeries, or a type built on it, whose data has a row per frame of `columns` values (one
  // value when 0), in `unit` once multiplied by `conversion`.
  void Series(const std::string& path, const char* ns, const char* type, const std::string& description,
              const std::vector<float>& data, hsize_t columns, const std::string& unit, float conversion) {
    Typed(path, ns, type);
    h5_.TextAttribute(path, "description", description);
    h5_.TextAttribute(path, "comments", "no comments");
    const std::string d = path + "/data";
    const hsize_t rows = columns == 0 ? data.size() : data.size() / columns;
    h5_.Float32s(d, data, columns == 0 ? std::vector<hsize_t>{rows} : std::vector<hsize_t>{rows, columns});
    h5_.Float32Attribute(d, "conversion", conversion);
    h5_.Float32Attribute(d, "offset", 0.0f);
    h5_.Float32Attribute(d, "resolution", -1.0f);
    h5_.TextAttribute(d, "unit", unit);
    if (timing_.timestamps.empty()) {
      h5_.Float64(path + "/starting_time", timing_.starting_time);
      h5_.Float32Attribute(path + "/starting_time", "rate", static_cast<float>(timing_.rate));
      h5_.TextAttribute(path + "/starting_time", "unit", "seconds");
    } else {
      h5_.Float64s(path + "/timestamps", timing_.timestamps, {timing_.timestamps.size()});
      h5_.Int32Attribute(path + "/timestamps", "interval", 1);
      h5_.TextAttribute(path + "/timestamps", "unit", "seconds");
    }
  }

 private:
  H5Writer& h5_;
  Timing timing_;
};

// One ndx-pose PoseEstimation: its nodes (joints of the skeleton), a series per node, and the
// cameras it links.
struct PoseGroup {
  std::string name, description, scorer;
  std::vector<int> joints;
  std::vector<int> cameras;  // ids
  hsize_t dims = 3;
  std::string unit;
  float conversion = 1.0f;
  std::vector<std::string> series_descriptions;  // per node
  std::string reference_frame, confidence_definition;
  std::vector<std::vector<float>> data;        // per node: rows x dims, NaN where unknown
  std::vector<std::vector<float>> confidence;  // per node: rows
};

void WritePoseGroup(NwbObjects& nwb, const PoseGroup& g, const Skeleton& skeleton) {
  H5Writer& h5 = nwb.h5();
  const std::string path = std::string(kBehavior) + "/" + g.name;
  nwb.Typed(path, kPose, "PoseEstimation");
  h5.Text(path + "/description", g.description);
  h5.Text(path + "/scorer", g.scorer);
  h5.Text(path + "/source_software", "df3d");
  h5.TextAttribute(path + "/source_software", "version", Version());
  if (g.joints.size() > 256) ThrowInputError("{}: more than 256 joints (ndx-pose's edges are 8-bit)", g.name);
  std::vector<std::string> nodes;
  std::vector<int> node_of_joint(skeleton.num_joints(), -1);
  for (const int j : g.joints) {
    node_of_joint[j] = static_cast<int>(nodes.size());
    nodes.push_back(CheckName(skeleton.joint_name(j), "skeleton " + skeleton.name()));
  }
  h5.Texts(path + "/nodes", nodes);
  std::vector<std::uint8_t> edges;
  for (const auto& [a, b] : skeleton.bones()) {
    if (node_of_joint[a] < 0 || node_of_joint[b] < 0) continue;
    edges.push_back(static_cast<std::uint8_t>(node_of_joint[a]));
    edges.push_back(static_cast<std::uint8_t>(node_of_joint[b]));
  }
  h5.UInt8s(path + "/edges", edges, {edges.size() / 2, 2});
  for (const int id : g.cameras) {
    h5.SoftLink(path + fmt::format("/camera_{}", id), fmt::format("/general/devices/camera_{}", id));
  }
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const std::string series = path + "/" + nodes[n];
    nwb.Series(series, kPose, "PoseEstimationSeries", g.series_descriptions[n], g.data[n], g.dims, g.unit,
               g.conversion);
    h5.Float32s(series + "/confidence", g.confidence[n], {g.confidence[n].size()});
    h5.TextAttribute(series + "/confidence", "definition", g.confidence_definition);
    h5.Text(series + "/reference_frame", g.reference_frame);
  }
}

PoseGroup Pose3d(const Results& r, const RigSetup& setup) {
  const Points3D& p = r.points;
  PoseGroup g;
  g.name = "PoseEstimation3D";
  g.description = fmt::format(
      "3D positions of the {} joints of skeleton '{}', seen by the cameras of rig '{}': "
      "df3d/pose3d/points3d.csv "
      "(df3d correct, pictorial structures over each camera's heatmap peaks; or df3d triangulate), with "
      "df3d/calibration/calibration.toml. NaN where fewer than two cameras saw a joint.",
      p.num_joints(), setup.skeleton.name(), setup.rig.name);
  g.scorer = "df3d: pose3d/points3d.csv";
  g.cameras = setup.rig.CameraIds();
  g.unit = "meters";
  g.conversion = 0.001f;  // stored in millimetres, as points3d.csv
  g.reference_frame =
      "df3d's world frame, that of df3d/calibration/calibration.toml: right-handed, millimetres, origin "
      "near the fly; x_camera = R X + t per camera";
  g.confidence_definition =
      "mean score (heatmap value, 0 to 1) of the 2D detections the joint was triangulated from";
  for (int j = 0; j < p.num_joints(); ++j) {
    g.joints.push_back(j);
    g.series_descriptions.push_back(
        fmt::format("3D position of {} (stored in millimetres)", setup.skeleton.joint_name(j)));
    std::vector<float>& data = g.data.emplace_back();
    std::vector<float>& confidence = g.confidence.emplace_back();
    for (int row = 0; row < p.num_frames(); ++row) {
      for (const double v : {p.x(row, j), p.y(row, j), p.z(row, j)}) data.push_back(static_cast<float>(v));
      confidence.push_back(static_cast<float>(p.score(row, j)));
    }
  }
  return g;
}

// The detections of camera index `c`, for the joints it sees or has detections of.
PoseGroup Pose2d(const Results& r, const RigSetup& setup, int c) {
  const RigCamera& camera = setup.rig.cameras[c];
  const std::size_t rows = r.points.fnum.size();
  PoseGroup g;
  g.name = fmt::format("PoseEstimation2D_camera_{}", camera.id);
  g.description = fmt::format(
      "2D positions of the joints camera {} sees, in its image (x = column, y = row): df3d's {} "
      "detections. NaN where the camera did not see a joint.",
      camera.id, r.points2d_path.filename() == "points2d_corrected.csv" ? "corrected" : "pose2d");
  g.scorer = "df3d: " + r.points2d_path.parent_path().filename().string() + "/" +
             r.points2d_path.filename().string();
  g.cameras = {camera.id};
  g.dims = 2;
  g.unit = "pixels";
  g.reference_frame = fmt::format(
      "pixels of camera {} ({}x{}): x = column, y = row, origin at the centre of the top-left pixel",
      camera.id, setup.rig.image_width, setup.rig.image_height);
  g.confidence_definition = "the detection's heatmap value (0 to 1)";
  std::vector<bool> seen(setup.skeleton.num_joints(), false);
  for (int j = 0; j < setup.skeleton.num_joints(); ++j) seen[j] = setup.visible(c, j);
  for (const Detection2D& d : r.detections) {
    if (d.camera == camera.id) seen[d.joint] = true;
  }
  std::vector<int> node_of_joint(seen.size(), -1);
  for (int j = 0; j < setup.skeleton.num_joints(); ++j) {
    if (!seen[j]) continue;
    node_of_joint[j] = static_cast<int>(g.joints.size());
    g.joints.push_back(j);
    g.series_descriptions.push_back(
        fmt::format("2D position of {} in camera {}'s image", setup.skeleton.joint_name(j), camera.id));
    g.data.emplace_back(rows * 2, kNaN);
    g.confidence.emplace_back(rows, kNaN);
  }
  for (const Detection2D& d : r.detections) {
    if (d.camera != camera.id) continue;
    const int n = node_of_joint[d.joint], row = r.row_of_frame.at(d.frame);
    g.data[n][2 * row] = static_cast<float>(d.x);
    g.data[n][2 * row + 1] = static_cast<float>(d.y);
    g.confidence[n][row] = static_cast<float>(d.score);
  }
  return g;
}

void WriteAngles(NwbObjects& nwb, const Angles& angles) {
  const std::string path = std::string(kBehavior) + "/JointAngles";
  nwb.Typed(path, kCore, "BehavioralTimeSeries");
  for (std::size_t a = 0; a < angles.names.size(); ++a) {
    std::vector<float> data;
    for (Eigen::Index row = 0; row < angles.values.rows(); ++row) {
      data.push_back(static_cast<float>(angles.values(row, static_cast<Eigen::Index>(a))));
    }
    nwb.Series(path + "/" + angles.names[a], kCore, "TimeSeries",
               fmt::format("joint angle {} of df3d angles (df3d/angles/angles.csv); NaN where masked",
                           angles.names[a]),
               data, 0, "degrees", 1.0f);
  }
}

void WriteNwb(const fs::path& path, const Results& r, const RigSetup& setup, const std::string& trial,
              const std::string& start_time) {
  H5Writer h5(path);
  NwbObjects nwb(h5, TimingOf(r.points.fnum, setup.rig.fps));
  nwb.TypeAttributes("/", kCore, "NWBFile");
  h5.TextAttribute("/", "nwb_version", "2.6.0");
  h5.Texts("/file_create_date", {UtcTimestamp()}, /*extendable=*/true);
  h5.Text("/identifier", NewUuid4());
  h5.Text("/session_description",
          fmt::format("{}: 3D pose of {} joints{}{}, by df3d {}", trial, r.points.num_joints(),
                      r.points2d_path.empty()
                          ? ""
                          : fmt::format(", 2D detections in {} cameras", setup.rig.num_cameras()),
                      r.angles ? ", joint angles" : "", Version()));
  h5.Text("/session_start_time", start_time);
  h5.Text("/timestamps_reference_time", start_time);
  for (const char* group : {"/acquisition", "/analysis", "/processing", "/stimulus", "/stimulus/presentation",
                            "/stimulus/templates", "/general", "/general/devices"}) {
    h5.Group(group);
  }
  h5.Text("/general/session_id", trial);
  for (const RigCamera& camera : setup.rig.cameras) {
    const std::string device = fmt::format("/general/devices/camera_{}", camera.id);
    nwb.Typed(device, kCore, "Device");
    h5.TextAttribute(device, "description",
                     fmt::format("camera {} of rig '{}': {}x{} pixels at {} Hz{}{}", camera.id,
                                 setup.rig.name, setup.rig.image_width, setup.rig.image_height, setup.rig.fps,
                                 camera.serial.empty() ? "" : ", serial " + camera.serial,
                                 camera.mirrored ? ", mirrored before the 2D network" : ""));
  }
  nwb.Typed(kBehavior, kCore, "ProcessingModule");
  h5.TextAttribute(kBehavior, "description", "df3d's pose estimation and joint angles of a tethered fly");
  WritePoseGroup(nwb, Pose3d(r, setup), setup.skeleton);
  if (!r.points2d_path.empty()) {
    for (int c = 0; c < setup.rig.num_cameras(); ++c)
      WritePoseGroup(nwb, Pose2d(r, setup, c), setup.skeleton);
  }
  if (r.angles) WriteAngles(nwb, *r.angles);
  h5.Close();
}

}  // namespace

fs::path ExportNwb(const fs::path& experiment, const fs::path& out, const std::string& trial,
                   const RigSetup& setup) {
  const Results results = ReadResults(experiment, setup);
  const std::string start_time = SessionStartTime(experiment);
  const fs::path file = out / (CheckName(trial, experiment.string()) + ".nwb");
  WritePathAtomically(
      file, [&](const fs::path& temporary) { WriteNwb(temporary, results, setup, trial, start_time); });
  return file;
}

}  // namespace df3d::exchange
