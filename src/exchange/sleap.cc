#include "df3d/exchange/sleap.h"

#include <fmt/ranges.h>
#include <hdf5.h>

#include <cmath>
#include <string>

#include "df3d/util/error.h"
#include "h5_handle.h"

namespace df3d::exchange {
namespace fs = std::filesystem;
namespace {

struct Dataset {
  std::vector<hsize_t> shape;
  std::vector<double> values;     // numeric datasets, C order
  std::vector<std::string> text;  // string datasets
};

Dataset Read(hid_t file, const char* name, const fs::path& path, bool strings) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) {
    ThrowInputError("{}: no dataset '{}' (is it a SLEAP analysis file? sleap-convert --format analysis)",
                    path.string(), name);
  }
  const H5Handle dataset(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  const H5Handle space(H5Dget_space(dataset.get()), H5Sclose);
  Dataset d;
  d.shape.resize(static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(space.get()))));
  H5Sget_simple_extent_dims(space.get(), d.shape.data(), nullptr);
  hsize_t count = 1;
  for (const hsize_t n : d.shape) count *= n;
  if (!strings) {
    d.values.resize(count);
    if (count > 0 &&
        H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()) < 0) {
      ThrowInputError("{}: dataset '{}' could not be read as numbers", path.string(), name);
    }
    return d;
  }
  const H5Handle type(H5Dget_type(dataset.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING || H5Tis_variable_str(type.get()) > 0) {
    ThrowInputError("{}: dataset '{}': expected fixed-length strings", path.string(), name);
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string buffer(count * size, '\0');
  if (count > 0 && H5Dread(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()) < 0) {
    ThrowInputError("{}: dataset '{}' could not be read", path.string(), name);
  }
  for (hsize_t i = 0; i < count; ++i) {
    std::string s = buffer.substr(i * size, size);
    s.erase(s.find_last_not_of('\0') + 1);
    d.text.push_back(s);
  }
  return d;
}

}  // namespace

std::vector<Detection2D> ReadSleapAnalysis(const fs::path& path, int camera, const Skeleton& skeleton,
                                           int track) {
  if (!fs::exists(path)) ThrowInputError("{}: no such file", path.string());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported here, not printed by HDF5
  const H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (file.get() < 0) ThrowInputError("{}: not an HDF5 file", path.string());
  const Dataset names = Read(file.get(), "node_names", path, true);
  const Dataset tracks = Read(file.get(), "tracks", path, false);
  if (tracks.shape.size() != 4 || tracks.shape[1] != 2 || tracks.shape[2] != names.text.size()) {
    ThrowInputError("{}: dataset 'tracks' has shape {}; expected (tracks, 2, {} nodes, frames)",
                    path.string(), fmt::format("({})", fmt::join(tracks.shape, ", ")), names.text.size());
  }
  const hsize_t num_tracks = tracks.shape[0], nodes = tracks.shape[2], frames = tracks.shape[3];
  if (track < 0 || static_cast<hsize_t>(track) >= num_tracks) {
    ThrowInputError("{}: no track {} ({} tracks)", path.string(), track, num_tracks);
  }
  Dataset scores;
  if (H5Lexists(file.get(), "point_scores", H5P_DEFAULT) > 0)
    scores = Read(file.get(), "point_scores", path, false);
  const bool have_scores = scores.shape.size() == 3 && scores.shape[0] == num_tracks &&
                           scores.shape[1] == nodes && scores.shape[2] == frames;
  std::vector<int> joint(nodes);
  for (hsize_t n = 0; n < nodes; ++n) {
    joint[n] = skeleton.JointIndex(names.text[n]);
    if (joint[n] < 0) {
      ThrowInputError("{}: node '{}' is not a joint of skeleton '{}' (rename the skeleton's nodes in SLEAP)",
                      path.string(), names.text[n], skeleton.name());
    }
  }
  std::vector<Detection2D> detections;
  const auto at = [&](hsize_t xy, hsize_t n, hsize_t f) {
    return tracks.values[((static_cast<hsize_t>(track) * 2 + xy) * nodes + n) * frames + f];
  };
  for (hsize_t f = 0; f < frames; ++f) {
    for (hsize_t n = 0; n < nodes; ++n) {
      const double x = at(0, n, f), y = at(1, n, f);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      double score =
          have_scores ? scores.values[(static_cast<hsize_t>(track) * nodes + n) * frames + f] : 1.0;
      if (!std::isfinite(score)) score = 0.0;
      detections.push_back({static_cast<int>(f), camera, joint[n], x, y, score});
    }
  }
  return detections;
}

}  // namespace df3d::exchange
