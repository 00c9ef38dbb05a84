#include "df3d/io/manifest.h"

#include <ctime>

#include <nlohmann/json.hpp>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/hash.h"
#include "df3d/util/version.h"

namespace df3d {
namespace fs = std::filesystem;
using nlohmann::json;

std::string FingerprintInput(const fs::path& experiment, const std::string& relative) {
  const fs::path path = experiment / relative;
  std::error_code ec;
  if (fs::is_directory(path, ec)) return "dir:" + HashDirectoryListing(path);
  if (fs::is_regular_file(path, ec)) return "file:" + HashFile(path);
  return "missing";
}

Manifest Manifest::Load(const fs::path& path) {
  Manifest manifest;
  std::error_code ec;
  if (!fs::exists(path, ec)) return manifest;
  const std::string text = ReadTextFile(path);
  try {
    const json root = json::parse(text);
    for (const auto& [stage, entry] : root.at("stages").items()) {
      StageRecord record;
      for (const auto& input : entry.at("inputs")) {
        record.inputs.push_back(
            {input.at("path").get<std::string>(), input.at("fingerprint").get<std::string>()});
      }
      for (const auto& [key, value] : entry.at("parameters").items()) {
        record.parameters[key] = value.get<std::string>();
      }
      record.outputs = entry.at("outputs").get<std::vector<std::string>>();
      record.df3d_version = entry.at("df3d_version").get<std::string>();
      record.finished_at = entry.at("finished_at").get<std::string>();
      record.seconds = entry.at("seconds").get<double>();
      manifest.stages_[stage] = std::move(record);
    }
  } catch (const json::exception& error) {
    ThrowInputError("{}: malformed manifest ({}); delete it to redo every stage", path.string(),
                    error.what());
  }
  return manifest;
}

void Manifest::Save(const fs::path& path) const {
  json stages = json::object();
  for (const auto& [stage, record] : stages_) {
    json inputs = json::array();
    for (const auto& input : record.inputs)
      inputs.push_back({{"path", input.path}, {"fingerprint", input.fingerprint}});
    stages[stage] = {{"inputs", inputs},
                     {"parameters", record.parameters},
                     {"outputs", record.outputs},
                     {"df3d_version", record.df3d_version},
                     {"finished_at", record.finished_at},
                     {"seconds", record.seconds}};
  }
  const json root = {{"format", "df3d-manifest"}, {"version", 1}, {"stages", stages}};
  WriteTextFileAtomically(path, root.dump(2) + "\n");
}

const StageRecord* Manifest::Find(std::string_view stage) const {
  const auto it = stages_.find(stage);
  return it == stages_.end() ? nullptr : &it->second;
}

void Manifest::Record(const std::string& stage, StageRecord record) { stages_[stage] = std::move(record); }

void Manifest::Remove(std::string_view stage) {
  const auto it = stages_.find(stage);
  if (it != stages_.end()) stages_.erase(it);
}

StageStatus CheckStage(const Manifest& manifest, std::string_view stage, const fs::path& experiment) {
  const StageRecord* record = manifest.Find(stage);
  if (record == nullptr) return {};
  for (const auto& input : record->inputs) {
    if (FingerprintInput(experiment, input.path) != input.fingerprint) {
      return {StageState::kStale, input.path + " changed"};
    }
  }
  for (const auto& output : record->outputs) {
    std::error_code ec;
    if (!fs::exists(experiment / output, ec)) return {StageState::kStale, output + " is missing"};
  }
  return {StageState::kDone, ""};
}

std::string UtcTimestamp(std::time_t time) {
  std::tm tm{};
  gmtime_r(&time, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

void RecordStage(const std::filesystem::path& experiment, const std::string& stage,
                 const std::vector<std::string>& inputs, std::map<std::string, std::string> parameters,
                 std::vector<std::string> outputs, double seconds) {
  StageRecord record;
  for (const auto& input : inputs) record.inputs.push_back({input, FingerprintInput(experiment, input)});
  record.parameters = std::move(parameters);
  record.outputs = std::move(outputs);
  record.df3d_version = Version();
  record.finished_at = UtcTimestamp();
  record.seconds = seconds;
  const std::filesystem::path path = experiment / "df3d" / "manifest.json";
  Manifest manifest = Manifest::Load(path);
  manifest.Record(stage, std::move(record));
  manifest.Save(path);
}

std::string ExperimentPath(const std::filesystem::path& path, const std::filesystem::path& experiment) {
  const std::filesystem::path relative = std::filesystem::relative(path, experiment);
  return relative.empty() || relative.string().starts_with("..") ? std::filesystem::absolute(path).string()
                                                                 : relative.string();
}

}  // namespace df3d
