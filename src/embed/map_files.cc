#include "df3d/embed/map_files.h"

#include <fmt/ranges.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "df3d/io/npy.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
constexpr const char* kFormat = "df3d-behaviour-map";
constexpr int kVersion = 1;

template <typename T>
std::vector<T> Load(const fs::path& path, std::size_t rows, std::size_t cols) {
  if (!fs::exists(path)) ThrowInputError("{}: missing (not a df3d behaviour map?)", path.string());
  const NpyArray array = ReadNpy(path);
  if (array.shape.size() != 2 || (rows && array.shape[0] != rows) || array.shape[1] != cols) {
    ThrowInputError("{}: shape ({}) does not match map.json (expected {} x {})", path.string(),
                    fmt::format("{}", fmt::join(array.shape, ", ")), rows ? std::to_string(rows) : "T", cols);
  }
  const T* data = array.data<T>();
  return std::vector<T>(data, data + array.size());
}

}  // namespace

void WriteBehaviourMap(const fs::path& dir, const BehaviourMap& map, const MapFeatures& features) {
  fs::create_directories(dir);
  nlohmann::json json;
  json["format"] = kFormat;
  json["version"] = kVersion;
  json["features"] = {{"kind", features.kind}, {"names", features.names}, {"cameras", features.cameras}};
  json["wavelet"] = {{"omega0", map.wavelet.omega0},
                     {"num_frequencies", map.wavelet.num_frequencies},
                     {"min_hz", map.wavelet.min_hz},
                     {"max_hz", map.wavelet.max_hz}};
  json["perplexity"] = map.perplexity;
  json["training_frames"] = map.training.rows();
  json["grid"] = {
      {"x0", map.frame.x0}, {"y0", map.frame.y0}, {"cell", map.frame.cell}, {"size", map.frame.size}};
  WriteTextFileAtomically(dir / "map.json", json.dump(2) + "\n");
  const std::size_t t = map.training.rows(), d = map.training.cols(), g = map.frame.size;
  WriteNpy(dir / "training_spectra.npy", {t, d}, map.training.data());
  WriteNpy(dir / "training_positions.npy", {t, 2}, map.training_positions.data());
  // Eigen arrays are column-major: write row-major copies (rows = y).
  const Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> density = map.density;
  const Eigen::Array<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> regions = map.regions;
  WriteNpy(dir / "density.npy", {g, g}, density.data());
  WriteNpy(dir / "regions.npy", {g, g}, regions.data());
}

BehaviourMap ReadBehaviourMap(const fs::path& dir, MapFeatures* features) {
  const fs::path json_path = dir / "map.json";
  if (!fs::exists(json_path)) ThrowInputError("{}: no map.json: not a map made by df3d embed", dir.string());
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadTextFile(json_path));
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not valid JSON ({})", json_path.string(), e.what());
  }
  BehaviourMap map;
  MapFeatures f;
  try {
    if (json.at("format") != kFormat || json.at("version") != kVersion) {
      ThrowInputError("{}: format {} version {}, expected {} version {}", json_path.string(),
                      json.at("format").dump(), json.at("version").dump(), kFormat, kVersion);
    }
    f.kind = json.at("features").at("kind").get<std::string>();
    f.names = json.at("features").at("names").get<std::vector<std::string>>();
    f.cameras = json.at("features").at("cameras").get<std::vector<int>>();
    const auto& w = json.at("wavelet");
    map.wavelet.omega0 = w.at("omega0").get<double>();
    map.wavelet.num_frequencies = w.at("num_frequencies").get<int>();
    map.wavelet.min_hz = w.at("min_hz").get<double>();
    map.wavelet.max_hz = w.at("max_hz").get<double>();
    map.perplexity = json.at("perplexity").get<double>();
    const auto& g = json.at("grid");
    map.frame.x0 = g.at("x0").get<double>();
    map.frame.y0 = g.at("y0").get<double>();
    map.frame.cell = g.at("cell").get<double>();
    map.frame.size = g.at("size").get<int>();
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: {}", json_path.string(), e.what());
  }
  map.features = static_cast<int>(f.names.size());
  const std::size_t d = static_cast<std::size_t>(map.features) * map.wavelet.num_frequencies;
  const std::vector<float> spectra = Load<float>(dir / "training_spectra.npy", 0, d);
  const std::size_t t = spectra.size() / std::max<std::size_t>(d, 1);
  map.training =
      Eigen::Map<const Spectra>(spectra.data(), static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(d));
  const std::vector<double> positions = Load<double>(dir / "training_positions.npy", t, 2);
  map.training_positions = Eigen::Map<const Embedding>(positions.data(), static_cast<Eigen::Index>(t), 2);
  const std::size_t size = map.frame.size;
  using RowArrayD = Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using RowArrayI = Eigen::Array<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const std::vector<double> density = Load<double>(dir / "density.npy", size, size);
  map.density = Eigen::Map<const RowArrayD>(density.data(), map.frame.size, map.frame.size);
  const std::vector<int> regions = Load<int>(dir / "regions.npy", size, size);
  map.regions = Eigen::Map<const RowArrayI>(regions.data(), map.frame.size, map.frame.size);
  if (features) *features = f;
  return map;
}

void WriteDensityImage(const fs::path& path, const Eigen::ArrayXXd& density, const Eigen::ArrayXXi& regions) {
  const int rows = static_cast<int>(density.rows()), cols = static_cast<int>(density.cols());
  const double top = std::max(density.maxCoeff(), 1e-300);
  cv::Mat grey(rows, cols, CV_8UC1);
  // Image rows run downwards, the map's y upwards: flip so the picture reads like a plot.
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      grey.at<std::uint8_t>(rows - 1 - r, c) =
          static_cast<std::uint8_t>(std::lround(255.0 * density(r, c) / top));
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  if (regions.size() == density.size()) {
    for (int r = 0; r + 1 < rows; ++r) {
      for (int c = 0; c + 1 < cols; ++c) {
        if (regions(r, c) != regions(r + 1, c) || regions(r, c) != regions(r, c + 1)) {
          colour.at<cv::Vec3b>(rows - 1 - r, c) = cv::Vec3b(255, 255, 255);
        }
      }
    }
  }
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", colour, png)) ThrowInputError("{}: could not encode the PNG", path.string());
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace df3d
