#include "df3d/io/calibration.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "df3d/io/csv.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/parse.h"
#include "toml_table.h"

namespace df3d {
using io_internal::TomlTable;

namespace {

Camera ParseCamera(const TomlTable& table, const std::string& key) {
  Camera camera;
  camera.name = table.String("name");
  const auto key_index = ParseInt(std::string_view(key).substr(4));
  const auto name_id = ParseInt(camera.name);
  if (name_id && *name_id >= 0) {
    camera.id = static_cast<int>(*name_id);
  } else if (key_index && *key_index >= 0) {
    camera.id = static_cast<int>(*key_index);
  } else {
    ThrowInputError(
        "{}: neither the table name nor `name` gives a camera id (expected cam_N or an integer name)",
        table.Where("name"));
  }
  if (table.Has("fisheye") && table.Bool("fisheye")) {
    ThrowInputError("{}: fisheye cameras are not supported (expected a pinhole camera)",
                    table.Where("fisheye"));
  }
  const std::vector<double> size = table.Doubles("size", 2);
  camera.width = static_cast<int>(size[0]);
  camera.height = static_cast<int>(size[1]);
  if (camera.width <= 0 || camera.height <= 0) {
    ThrowInputError("{}: expected a positive [width, height]", table.Where("size"));
  }

  const std::vector<double> m = table.Matrix("matrix", 3, 3);
  const bool pinhole = m[1] == 0.0 && m[3] == 0.0 && m[6] == 0.0 && m[7] == 0.0 && m[8] == 1.0;
  if (!pinhole || !(m[0] > 0.0) || !(m[4] > 0.0)) {
    ThrowInputError("{}: expected [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0 (no skew)",
                    table.Where("matrix"));
  }
  camera.intrinsics = {m[0], m[4], m[2], m[5]};

  const std::vector<double> distortions = table.Doubles("distortions");
  if (distortions.size() < 4 || distortions.size() > 14) {
    ThrowInputError("{}: expected OpenCV's k1, k2, p1, p2[, k3] (4 or 5 numbers)",
                    table.Where("distortions"));
  }
  for (std::size_t i = 5; i < distortions.size(); ++i) {
    if (distortions[i] != 0.0) {
      ThrowInputError("{}: OpenCV's rational/thin-prism coefficients (beyond k3) are not supported",
                      table.Where("distortions"));
    }
  }
  for (std::size_t i = 0; i < std::min<std::size_t>(5, distortions.size()); ++i) {
    camera.distortion[i] = distortions[i];
  }
  if (table.Has("radial_xy")) {
    const std::vector<double> radial = table.Doubles("radial_xy", 4);
    camera.distortion_model = DistortionModel::kRadialXY;
    camera.distortion = {radial[0], radial[1], radial[2], radial[3], 0.0};
  }

  const std::vector<double> rotation = table.Doubles("rotation", 3);
  const std::vector<double> translation = table.Doubles("translation", 3);
  camera.rotation = {rotation[0], rotation[1], rotation[2]};
  camera.translation = {translation[0], translation[1], translation[2]};
  const bool finite = camera.intrinsics.allFinite() && camera.rotation.allFinite() &&
                      camera.translation.allFinite() &&
                      std::all_of(camera.distortion.begin(), camera.distortion.end(),
                                  [](double v) { return std::isfinite(v); });
  if (!finite)
    ThrowInputError("{}: parameters must be finite numbers (found NaN or inf)", table.Where("rotation"));
  return camera;
}

// A TOML float: always with a decimal point or exponent; nan and inf as TOML spells them.
std::string TomlFloat(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::string text = fmt::format("{}", value);
  if (text.find_first_of(".eE") == std::string::npos) text += ".0";
  return text;
}

std::string TomlList(const double* values, int count) {
  std::string text = "[ ";
  for (int i = 0; i < count; ++i) text += (i ? ", " : "") + TomlFloat(values[i]);
  return text + " ]";
}

}  // namespace

CameraGroup ParseCalibration(const std::string& text, const std::string& origin) {
  const TomlTable root(io_internal::ParseToml(text, origin), origin);
  CameraGroup group;
  std::set<int> ids;
  for (const auto& key : root.Keys()) {
    if (key == "metadata") {
      for (const auto& [name, node] : root.Table("metadata").table()) {
        std::ostringstream value;
        node.visit([&value](const auto& typed) { value << typed; });
        group.metadata.emplace_back(std::string(name.str()), value.str());
      }
      continue;
    }
    if (key.rfind("cam_", 0) != 0) continue;
    Camera camera = ParseCamera(root.Table(key), key);
    if (!ids.insert(camera.id).second) {
      ThrowInputError("{}: camera id {} appears twice", root.Where(key), camera.id);
    }
    group.cameras.push_back(std::move(camera));
  }
  if (group.cameras.empty()) ThrowInputError("{}: no [cam_N] tables (expected one per camera)", origin);
  std::sort(group.cameras.begin(), group.cameras.end(),
            [](const Camera& a, const Camera& b) { return a.id < b.id; });
  return group;
}

CameraGroup ReadCalibration(const std::filesystem::path& path) {
  return ParseCalibration(ReadTextFile(path), path.string());
}

std::string FormatCalibration(const CameraGroup& group) {
  std::string out;
  for (std::size_t i = 0; i < group.cameras.size(); ++i) {
    const Camera& c = group.cameras[i];
    const Eigen::Matrix3d k = c.CalibrationMatrix();
    std::array<double, 5> opencv = c.distortion;
    if (c.distortion_model == DistortionModel::kRadialXY) {
      opencv = {0.5 * (c.distortion[0] + c.distortion[2]), 0.5 * (c.distortion[1] + c.distortion[3]), 0.0,
                0.0, 0.0};
    }
    out += fmt::format("[cam_{}]\nname = \"{}\"\nsize = [ {}, {} ]\n", c.id,
                       c.name.empty() ? std::to_string(c.id) : c.name, c.width, c.height);
    out += "matrix = [ ";
    for (int r = 0; r < 3; ++r) {
      const double row[3] = {k(r, 0), k(r, 1), k(r, 2)};
      out += (r ? ", " : "") + TomlList(row, 3);
    }
    out += " ]\n";
    out += "distortions = " + TomlList(opencv.data(), 5) + "\n";
    out += "rotation = " + TomlList(c.rotation.data(), 3) + "\n";
    out += "translation = " + TomlList(c.translation.data(), 3) + "\n";
    if (c.distortion_model == DistortionModel::kRadialXY) {
      out += "radial_xy = " + TomlList(c.distortion.data(), 4) + "\n";
    }
    out += "\n";
  }
  out += "[metadata]\n";
  for (const auto& [key, value] : group.metadata) out += key + " = " + value + "\n";
  return out;
}

void WriteCalibration(const std::filesystem::path& path, const CameraGroup& group) {
  WriteTextFileAtomically(path, FormatCalibration(group));
}

void CheckCalibrationCoversRig(const CameraGroup& group, const Rig& rig, const std::string& origin) {
  for (const auto& rig_camera : rig.cameras) {
    const Camera* camera = group.Find(rig_camera.id);
    if (camera == nullptr) {
      ThrowInputError("{}: no [cam_{}] for camera {} of rig '{}'", origin, rig_camera.id, rig_camera.id,
                      rig.name);
    }
    if (camera->width != rig.image_width || camera->height != rig.image_height) {
      ThrowInputError("{}: camera {} has size {}x{}, but rig '{}' records {}x{}", origin, camera->id,
                      camera->width, camera->height, rig.name, rig.image_width, rig.image_height);
    }
  }
}

CameraGroup InRigOrder(const CameraGroup& group, const Rig& rig, const std::string& origin) {
  CameraGroup ordered;
  for (const RigCamera& rc : rig.cameras) {
    const Camera* camera = group.Find(rc.id);
    if (camera == nullptr) ThrowInputError("{}: no camera {} (the rig has it)", origin, rc.id);
    ordered.cameras.push_back(*camera);
  }
  return ordered;
}

}  // namespace df3d
