// <exp>/df3d/manifest.json: one entry per finished stage — its inputs with a fingerprint, its
// parameters, df3d's version and timings. A stage whose entry is missing, or whose inputs no
// longer match their fingerprints, is not done.
#pragma once

#include <array>
#include <ctime>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace df3d {

// The stages of the pipeline, in the order `df3d run` runs them.
inline constexpr std::array<std::string_view, 5> kPipelineStages = {"pose2d", "calibrate", "correct",
                                                                    "angles", "report"};

struct ManifestInput {
  // Relative to the experiment folder ("images", "df3d/pose2d/points2d.csv").
  std::string path;
  // FingerprintInput() of it when the stage ran.
  std::string fingerprint;
};

struct StageRecord {
  std::vector<ManifestInput> inputs;
  // The stage's effective options, "key" -> TOML value.
  std::map<std::string, std::string> parameters;
  std::vector<std::string> outputs;
  std::string df3d_version;
  std::string finished_at;  // ISO 8601, UTC
  double seconds = 0.0;
};

// Fingerprint of `relative` inside `experiment`: a folder by its listing, a file by its
// contents; "missing" if it does not exist.
std::string FingerprintInput(const std::filesystem::path& experiment, const std::string& relative);

class Manifest {
 public:
  // An empty manifest if the file does not exist; InputError naming it if it is malformed.
  static Manifest Load(const std::filesystem::path& path);
  // Writes atomically.
  void Save(const std::filesystem::path& path) const;

  const StageRecord* Find(std::string_view stage) const;
  void Record(const std::string& stage, StageRecord record);
  void Remove(std::string_view stage);
  const std::map<std::string, StageRecord, std::less<>>& stages() const { return stages_; }

 private:
  std::map<std::string, StageRecord, std::less<>> stages_;
};

enum class StageState { kNotDone, kDone, kStale };

struct StageStatus {
  StageState state = StageState::kNotDone;
  // For kStale: which input or output changed.
  std::string reason;
};

// Whether `stage` is done in `experiment`: recorded, every input unchanged and every output
// still present.
StageStatus CheckStage(const Manifest& manifest, std::string_view stage,
                       const std::filesystem::path& experiment);

// A time (by default now) as ISO 8601 in UTC ("2026-12-14T02:03:04Z").
std::string UtcTimestamp(std::time_t time = std::time(nullptr));

// `path` as a manifest records it: relative to `experiment` when it lies inside it, else absolute.
std::string ExperimentPath(const std::filesystem::path& path, const std::filesystem::path& experiment);

// Records a finished stage in <experiment>/df3d/manifest.json (loaded, updated, saved
// atomically): its inputs (relative paths, fingerprinted now), parameters, outputs, df3d's
// version, the time and how long it took.
void RecordStage(const std::filesystem::path& experiment, const std::string& stage,
                 const std::vector<std::string>& inputs, std::map<std::string, std::string> parameters,
                 std::vector<std::string> outputs, double seconds);

}  // namespace df3d
