// df3d embed: behaviour maps of many experiments (joint angles or 2D poses -> wavelets -> t-SNE ->
// density -> watershed regions), or new experiments placed on an existing map (--apply).
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "commands.h"
#include "df3d/embed/embed.h"
#include "df3d/embed/joint_angles.h"
#include "df3d/embed/map_files.h"
#include "df3d/io/angles.h"
#include "df3d/io/config_files.h"
#include "df3d/io/csv.h"
#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/progress.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct EmbedCommandOptions {
  std::vector<std::string> experiments;
  std::string out;
  std::string apply;         // an existing map folder
  std::string features;      // empty: angles, or the --apply map's
  std::vector<int> cameras;  // --features 2d
  std::string groups;        // CSV experiment,group
  std::string rig;
  int threads = -1;
};

// experiment -> group, from a CSV with columns experiment,group.
std::map<std::string, std::string> ReadGroups(const fs::path& path) {
  if (!fs::exists(path)) ThrowInputError("{}: no such file (--groups)", path.string());
  CsvReader csv(path);
  const int experiment = csv.RequireColumn("experiment"), group = csv.RequireColumn("group");
  std::map<std::string, std::string> groups;
  while (csv.Next()) groups[std::string(csv.Field(experiment))] = std::string(csv.Field(group));
  return groups;
}

// By default an experiment's group is the name of the folder holding it (data/MDN/fly1 -> MDN).
std::string GroupOf(const std::string& experiment, const std::map<std::string, std::string>& groups) {
  if (const auto it = groups.find(experiment); it != groups.end()) return it->second;
  if (!groups.empty()) ThrowInputError("{}: not in the --groups file", experiment);
  return fs::weakly_canonical(fs::absolute(experiment)).parent_path().filename().string();
}

FeatureStream AngleStream(const std::string& experiment, double fps) {
  const fs::path path = fs::path(experiment) / "df3d" / "angles" / "angles.csv";
  if (!fs::exists(path))
    ThrowInputError("{}: no such file (run df3d angles {} first)", path.string(), experiment);
  const Angles angles = ReadAngles(path);
  if (angles.names != JointAngleNames()) {
    ThrowInputError("{}: columns are not df3d's 34 joint angles (first: {})", path.string(),
                    angles.names.empty() ? "none" : angles.names[0]);
  }
  FeatureStream stream;
  stream.experiment = experiment;
  stream.fnum = angles.fnum;
  stream.traces = angles.values;
  stream.fps = fps;
  return stream;
}

// One stream per camera: x and y of the 19 joints of the side the camera sees most of, left-side
// cameras mirrored onto the right side's joints (as the 2D network sees them).
std::vector<FeatureStream> PoseStreams(const std::string& experiment, const RigSetup& setup,
                                       const std::vector<int>& cameras) {
  fs::path path = fs::path(experiment) / "df3d" / "pose3d" / "points2d_corrected.csv";
  if (!fs::exists(path)) path = fs::path(experiment) / "df3d" / "pose2d" / "points2d.csv";
  if (!fs::exists(path)) ThrowInputError("{}: no 2D poses (run df3d pose2d first)", experiment);
  Points2DReadOptions read;
  read.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadPoints2D(path, setup.skeleton, read);
  int frames = 0;
  for (const Detection2D& d : detections) frames = std::max(frames, d.frame + 1);
  const Skeleton& skeleton = setup.skeleton;
  const int half = skeleton.num_joints() / 2;
  std::vector<FeatureStream> streams;
  for (const int id : cameras) {
    const int c = setup.rig.CameraIndex(id);
    if (c < 0) ThrowInputError("--cameras: camera {} is not in rig {}", id, setup.rig.name);
    int right = 0, left = 0;
    for (int j = 0; j < skeleton.num_joints(); ++j) (j < half ? right : left) += setup.visible(c, j) ? 1 : 0;
    const bool mirror = left > right;
    FeatureStream stream;
    stream.experiment = experiment;
    stream.camera = id;
    stream.fps = setup.rig.fps;
    stream.traces = Eigen::ArrayXXd::Constant(frames, 2 * half, std::nan(""));
    for (int f = 0; f < frames; ++f) stream.fnum.push_back(f);
    for (const Detection2D& d : detections) {
      if (d.camera != id) continue;
      const int slot = mirror ? skeleton.mirror()[d.joint] : d.joint;
      if (slot < 0 || slot >= half) continue;  // the other side's joints
      stream.traces(d.frame, 2 * slot) = mirror ? setup.rig.image_width - 1 - d.x : d.x;
      stream.traces(d.frame, 2 * slot + 1) = d.y;
    }
    streams.push_back(std::move(stream));
  }
  return streams;
}

EmbedOptions OptionsFromConfig(const Config& config) {
  EmbedOptions o;
  o.wavelet.omega0 = config.Double("embed.omega0");
  o.wavelet.num_frequencies = static_cast<int>(config.Int("embed.num_frequencies"));
  o.wavelet.min_hz = config.Double("embed.min_hz");
  o.wavelet.max_hz = config.Double("embed.max_hz");
  o.perplexity = config.Double("embed.perplexity");
  o.training_size = static_cast<int>(config.Int("embed.training_size"));
  o.pool_frames = static_cast<int>(config.Int("embed.pool_frames"));
  o.pool_samples = static_cast<int>(config.Int("embed.pool_samples"));
  o.min_per_region = static_cast<int>(config.Int("embed.min_per_region"));
  o.tsne.iterations = static_cast<int>(config.Int("embed.iterations"));
  o.density.grid = static_cast<int>(config.Int("embed.grid"));
  o.density.sigma_px = config.Double("embed.sigma_px");
  o.seed = static_cast<std::uint64_t>(config.Int("embed.seed"));
  o.threads = static_cast<int>(config.Int("embed.threads"));
  return o;
}

void WriteOutputs(const fs::path& dir, const std::vector<FeatureStream>& streams, const EmbedResult& result,
                  const EmbedOptions& options, bool two_d, bool write_map, const MapFeatures& features) {
  // embedding.npy and labels.csv: every frame of every stream, in order.
  std::int64_t rows = 0;
  for (const auto& s : streams) rows += s.traces.rows();
  std::vector<double> embedding;
  embedding.reserve(2 * rows);
  std::ostringstream labels;
  labels << "experiment,frame,x,y,region" << (two_d ? ",camera" : "") << "\n";
  std::map<int, std::map<std::string, std::int64_t>> by_group;
  std::map<int, std::set<std::string>> experiments;
  std::map<std::string, std::vector<Eigen::Vector2d>> group_points;
  for (std::size_t s = 0; s < streams.size(); ++s) {
    const StreamPlacement& p = result.placements[s];
    for (Eigen::Index r = 0; r < p.positions.rows(); ++r) {
      const double x = p.positions(r, 0), y = p.positions(r, 1);
      embedding.push_back(x);
      embedding.push_back(y);
      labels << CsvField(streams[s].experiment) << ',' << streams[s].fnum[r] << ',' << FormatDouble(x) << ','
             << FormatDouble(y) << ',' << p.regions[r];
      if (two_d) labels << ',' << streams[s].camera;
      labels << '\n';
      if (p.regions[r] > 0) {
        by_group[p.regions[r]][streams[s].group] += 1;
        experiments[p.regions[r]].insert(streams[s].experiment);
        group_points[streams[s].group].emplace_back(x, y);
      }
    }
  }
  WriteNpy(dir / "embedding.npy", {static_cast<std::size_t>(rows), 2}, embedding.data());
  WriteTextFileAtomically(dir / "labels.csv", labels.str());
  std::ostringstream regions;
  regions << "region,frames,experiments,dominant_group,dominant_share\n";
  for (const auto& [region, groups] : by_group) {
    std::int64_t total = 0, best = 0;
    std::string dominant;
    for (const auto& [g, n] : groups) {
      total += n;
      if (n > best) best = n, dominant = g;
    }
    regions << region << ',' << total << ',' << experiments[region].size() << ',' << CsvField(dominant) << ','
            << fmt::format("{:.4f}", static_cast<double>(best) / total) << '\n';
  }
  WriteTextFileAtomically(dir / "regions.csv", regions.str());
  const BehaviourMap& map = result.map;
  WriteDensityImage(dir / "density.png", map.density);
  WriteDensityImage(dir / "regions.png", map.density, map.regions);
  for (const auto& [group, points] : group_points) {
    Embedding y(static_cast<Eigen::Index>(points.size()), 2);
    for (std::size_t i = 0; i < points.size(); ++i) y.row(i) = points[i].transpose();
    std::string safe = group;  // a file name: anything but letters, digits and _.- becomes _
    for (char& c : safe) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.' && c != '-') c = '_';
    }
    WriteDensityImage(dir / ("group_" + safe + ".png"), PointDensity(y, map.frame, options.density),
                      map.regions);
  }
  if (write_map) WriteBehaviourMap(dir / "map", map, features);
  const EmbedReport& r = result.report;
  nlohmann::json report = {{"frames", r.frames},
                           {"frames_without_data", r.frames_without_data},
                           {"training_frames", r.training_frames},
                           {"regions", r.regions},
                           {"kl_divergence", r.kl_divergence},
                           {"experiments", streams.size()},
                           {"features", features.kind},
                           {"seconds",
                            {{"wavelets", r.seconds_wavelets},
                             {"sampling", r.seconds_sampling},
                             {"tsne", r.seconds_tsne},
                             {"reembed", r.seconds_reembed},
                             {"density", r.seconds_density}}}};
  WriteTextFileAtomically(dir / "report.json", report.dump(2) + "\n");
}

int RunEmbed(EmbedCommandOptions options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  Config config = MakeConfig(global);
  if (options.threads >= 0) config.Set("embed.threads=" + std::to_string(options.threads));
  const EmbedOptions embed = OptionsFromConfig(config);
  if (options.experiments.empty()) ThrowInputError("embed: give one or more experiment folders");
  const fs::path out_dir = options.out;
  if (fs::exists(out_dir) && !fs::is_empty(out_dir) && !fs::exists(out_dir / "labels.csv")) {
    ThrowInputError("{}: exists and is not a df3d embed folder; not replacing it", out_dir.string());
  }
  BehaviourMap map;
  MapFeatures features;
  const bool apply = !options.apply.empty();
  if (apply) {
    map = ReadBehaviourMap(fs::path(options.apply) / "map", &features);
    if (fs::weakly_canonical(options.apply) == fs::weakly_canonical(out_dir)) {
      ThrowInputError("--apply {} and --out {} are the same folder", options.apply, options.out);
    }
    if (!options.features.empty() && options.features != features.kind) {
      ThrowInputError("--apply {}: the map was made from {} features; --features {} cannot be placed on it",
                      options.apply, features.kind, options.features);
    }
    if (!options.cameras.empty() && options.cameras != features.cameras) {
      ThrowInputError(
          "--apply {}: the map was made from other cameras than --cameras gives; leave --cameras out",
          options.apply);
    }
  } else {
    features.kind = options.features.empty() ? "angles" : options.features;
    features.cameras = options.cameras;
  }
  if (features.kind != "angles" && features.kind != "2d") {
    ThrowInputError("--features {}: expected angles or 2d", features.kind);
  }
  const bool two_d = features.kind == "2d";
  if (two_d && features.cameras.empty()) ThrowInputError("--features 2d needs --cameras (e.g. 1,2,3)");
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const std::map<std::string, std::string> groups =
      options.groups.empty() ? std::map<std::string, std::string>{} : ReadGroups(options.groups);
  std::vector<FeatureStream> streams;
  for (const std::string& experiment : options.experiments) {
    if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment);
    std::vector<FeatureStream> s;
    if (two_d) {
      s = PoseStreams(experiment, setup, features.cameras);
    } else {
      s.push_back(AngleStream(experiment, setup.rig.fps));
    }
    for (FeatureStream& stream : s) {
      stream.group = GroupOf(experiment, groups);
      streams.push_back(std::move(stream));
    }
  }
  if (!apply) {
    if (two_d) {
      for (int j = 0; j < setup.skeleton.num_joints() / 2; ++j) {
        features.names.push_back(setup.skeleton.joint_name(j) + "_x");
        features.names.push_back(setup.skeleton.joint_name(j) + "_y");
      }
    } else {
      features.names = JointAngleNames();
    }
  }
  // A log line per stage, and a progress bar over the frames re-embedded.
  std::unique_ptr<ProgressBar> bar;
  std::int64_t shown = 0;
  const auto progress = [&](const std::string& stage, std::int64_t done, std::int64_t total) {
    if (done == 0) {
      spdlog::info("embed: {}", stage);
      if (stage == "re-embedding" && total > 0 && !global.quiet) {
        ProgressOptions bar_options;
        bar_options.line_interval_s = config.Double("progress.line_interval_s");
        bar = std::make_unique<ProgressBar>("re-embedding", static_cast<std::size_t>(total), bar_options);
      }
      return;
    }
    if (bar) bar->Advance(static_cast<std::size_t>(done - shown));
    shown = done;
  };
  const EmbedResult result =
      apply ? ApplyMap(map, streams, embed, progress) : BuildMap(streams, embed, progress);

  AtomicDirectory folder(out_dir);
  WriteOutputs(folder.temporary_path(), streams, result, embed, two_d, !apply, features);
  folder.Commit();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const EmbedReport& r = result.report;
  const std::string what =
      fmt::format("{} frames of {} experiment{}{}", r.frames, options.experiments.size(),
                  options.experiments.size() == 1 ? "" : "s", two_d ? " (2D poses)" : "");
  if (apply) {
    out << fmt::format("{} placed on the map of {} ({} regions) in {:.1f} s\n", what, options.apply,
                       r.regions, seconds);
  } else {
    out << fmt::format("{} on {} regions ({} training frames, t-SNE KL {:.3f}) in {:.1f} s\n", what,
                       r.regions, r.training_frames, r.kl_divergence, seconds);
  }
  if (r.frames_without_data > 0) out << r.frames_without_data << " frames without any data (region 0)\n";
  out << "wrote " << out_dir.string() << "\n";
  return kExitOk;
}

}  // namespace

Command AddEmbedCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<EmbedCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "embed",
      "Behaviour maps: wavelet spectra of joint angles (or 2D poses), t-SNE with KL divergences, "
      "density, watershed regions; --apply places new experiments on an existing map");
  command->add_option("experiments", options->experiments, "Experiment folders (with df3d/angles/angles.csv)")
      ->required();
  command
      ->add_option("--out", options->out, "Folder to write (replaced if it is an earlier df3d embed output)")
      ->required();
  command->add_option("--apply", options->apply,
                      "An earlier df3d embed output: place the experiments on its map");
  command->add_option("--features", options->features, "angles (3D joint angles, default) or 2d (2D poses)");
  command->add_option("--cameras", options->cameras, "--features 2d: cameras, each a separate stream")
      ->delimiter(',');
  command->add_option(
      "--groups", options->groups,
      "CSV with columns experiment,group (default: the name of each experiment's parent folder)");
  AddRigOption(command, &options->rig);
  command->add_option("--threads", options->threads, "Threads (0: every core)");
  return {command, [options, &global, &out] { return RunEmbed(*options, global, out); }};
}

}  // namespace df3d::cli
