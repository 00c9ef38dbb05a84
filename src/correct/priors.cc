#include "df3d/correct/priors.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/stats.h"

namespace df3d {
namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

namespace {
constexpr int kTableSize = 1024;
}  // namespace

double BonePrior::LogDensity(double length) const {
  if (!beta) {
    const double z = (length - mean) / sd;
    return -0.5 * z * z;
  }
  DF3D_CHECK(!table_.empty());
  const double u = std::clamp(length / scale * kTableSize - 0.5, 0.0, kTableSize - 1.0);
  const int i = std::min(static_cast<int>(u), kTableSize - 2);
  const double t = u - i;
  return (1.0 - t) * table_[i] + t * table_[i + 1];
}

void BonePrior::Tabulate() {
  if (!beta) return;
  table_.resize(kTableSize);
  for (int i = 0; i < kTableSize; ++i) {
    const double x = (i + 0.5) / kTableSize;
    table_[i] = (alpha - 1.0) * std::log(x) + (beta_b - 1.0) * std::log(1.0 - x);
  }
}

std::vector<BonePrior> LearnBonePriors(const Points3D& points, const Skeleton& skeleton,
                                       const PriorOptions& options) {
  const auto& bones = skeleton.bones();
  const auto& mirror = skeleton.mirror();
  // A bone and its mirror image pool their samples.
  std::map<std::pair<int, int>, std::vector<double>> samples;
  auto key = [&](int a, int b) {
    const std::pair<int, int> direct = std::minmax(a, b), mirrored = std::minmax(mirror[a], mirror[b]);
    return std::min(direct, mirrored);
  };
  for (int row = 0; row < points.num_frames(); ++row) {
    for (const auto& [a, b] : bones) {
      const bool confident = points.ncams(row, a) >= 3 && points.ncams(row, b) >= 3 &&
                             points.error(row, a) <= options.confident_error_px &&
                             points.error(row, b) <= options.confident_error_px;
      if (confident) samples[key(a, b)].push_back((points.Position(row, a) - points.Position(row, b)).norm());
    }
  }
  std::vector<BonePrior> priors;
  for (const auto& [a, b] : bones) {
    const auto it = samples.find(key(a, b));
    if (it == samples.end() || static_cast<int>(it->second.size()) < options.min_samples) continue;
    const std::vector<double>& s = it->second;
    BonePrior prior;
    prior.parent = a;
    prior.child = b;
    prior.samples = static_cast<int>(s.size());
    // Robust moments: median and scaled median absolute deviation (a few wrong frames remain).
    const double median = Median(s);
    std::vector<double> deviation;
    for (const double v : s) deviation.push_back(std::abs(v - median));
    prior.mean = median;
    prior.sd = std::max(options.min_sd, 1.4826 * Median(std::move(deviation)));
    for (const auto& suffix : options.beta_children) prior.beta |= EndsWith(skeleton.joint_name(b), suffix);
    if (prior.beta) {
      // Method of moments on length / (2 x median), which lies in (0, 1).
      prior.scale = 2.0 * median;
      const double m = 0.5, v = std::pow(prior.sd / prior.scale, 2);
      const double common = m * (1.0 - m) / v - 1.0;
      prior.alpha = std::max(1.01, m * common);
      prior.beta_b = std::max(1.01, (1.0 - m) * common);
      prior.Tabulate();
    }
    priors.push_back(prior);
  }
  return priors;
}

std::vector<BonePrior> ReadBonePriors(const std::filesystem::path& path, const Skeleton& skeleton) {
  const std::string origin = path.string();
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(ReadTextFile(path));
  } catch (const nlohmann::json::exception& e) {
    ThrowInputError("{}: not JSON ({})", origin, e.what());
  }
  if (!report.is_object() || !report.contains("bone_priors") || !report["bone_priors"].is_array()) {
    ThrowInputError("{}: no \"bone_priors\" array (expected a report.json of df3d correct)", origin);
  }
  std::vector<BonePrior> priors;
  int index = 0;
  for (const auto& entry : report["bone_priors"]) {
    const std::string where = fmt::format("{}: bone_priors[{}]", origin, index++);
    auto number = [&](const char* key) {
      if (!entry.contains(key) || !entry[key].is_number() || !(entry[key].get<double>() > 0.0)) {
        ThrowInputError("{}: \"{}\" must be a positive number", where, key);
      }
      return entry[key].get<double>();
    };
    const std::string bone = entry.value("bone", "");
    const auto dash = bone.find('-');
    const int a = dash == std::string::npos ? -1 : skeleton.JointIndex(bone.substr(0, dash));
    const int b = dash == std::string::npos ? -1 : skeleton.JointIndex(bone.substr(dash + 1));
    if (a < 0 || b < 0)
      ThrowInputError("{}: bone '{}' is not two joints of skeleton '{}'", where, bone, skeleton.name());
    BonePrior prior;
    prior.parent = a;
    prior.child = b;
    prior.mean = number("mean");
    prior.sd = number("sd");
    prior.samples = entry.value("samples", 0);
    prior.beta = entry.value("distribution", "gaussian") == "beta";
    if (prior.beta) {
      prior.alpha = number("alpha");
      prior.beta_b = number("beta");
      prior.scale = number("scale");
      prior.Tabulate();
    }
    priors.push_back(prior);
  }
  return priors;
}

}  // namespace df3d
