// Behaviour maps on synthetic optogenetic trials (MDN: backward walking, aDN: grooming, control:
// forward walking during the 5 s of stimulation):
//   a. the trials, their 3D keypoints with 0.01 noise and their 34 joint angles;
//   b. t-SNE of 10,000 frames phase by phase, with the kNN distances, P and the embedding written
//      for bench/embed_reference.py (sklearn on the very same distances);
//   c. the whole pipeline (BuildMap), how well its regions match the true behaviours, and whether
//      a frame's nearest neighbour from another fly does the same behaviour;
//   d. 2D poses of cameras 1-3 against 3D angles: are the maps' regions camera-enriched?
//
//   df3d_embed_bench OUT_DIR [--flies N (multiple of 3, default 12)] [--threads T (default 2)]
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "df3d/embed/embed.h"
#include "df3d/embed/joint_angles.h"
#include "df3d/io/config_files.h"
#include "df3d/io/npy.h"
#include "df3d/io/points3d.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/recording.h"

namespace {

using namespace df3d;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kFrames = 900;  // one 9 s trial at 100 fps
constexpr double kFps = 100.0;
constexpr double kNoise = 0.01;  // world units, on every coordinate
constexpr int kTsneFrames = 10000;
constexpr int kNumBehaviours = 4;
const std::array<int, 3> kCameras = {1, 2, 3};  // the right side and the front

double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct Trial {
  std::string genotype;
  std::uint64_t seed = 0;
  std::vector<std::vector<Eigen::Vector3d>> keypoints;  // noise-free, frames x joints, world
  std::vector<synth::FrameLabel> labels;
};

Trial MakeTrial(const RigSetup& setup, int index) {
  static const std::array<const char*, 3> kGenotypes = {"MDN", "aDN", "control"};
  Trial trial;
  trial.genotype = kGenotypes[index % 3];
  trial.seed = 1 + static_cast<std::uint64_t>(index);
  const auto bouts = synth::PlanTrial(trial.genotype, kFrames, kFps, trial.seed);
  const auto poses = synth::GeneratePoses(bouts, kFps, trial.seed);
  trial.keypoints = synth::WorldKeypoints(synth::FlyModel(trial.seed), synth::AnimalFrame(setup.rig), poses,
                                          setup.skeleton);
  trial.labels = synth::LabelFrames(bouts);
  return trial;
}

// The joint angles of `trial` after Gaussian noise of kNoise on every 3D coordinate.
FeatureStream AngleStream(const Trial& trial, int index, const Skeleton& skeleton, std::uint64_t noise_seed,
                          int camera = -1) {
  std::mt19937_64 rng(noise_seed);
  std::normal_distribution<double> noise(0.0, kNoise);
  const int frames = static_cast<int>(trial.keypoints.size());
  Points3D points = Points3D::Unknown(frames, skeleton.num_joints());
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      const Eigen::Vector3d jitter(noise(rng), noise(rng), noise(rng));
      points.SetPosition(f, j, trial.keypoints[f][j] + jitter);
    }
  }
  const Angles angles = ComputeJointAngles(points, skeleton, kFps);
  FeatureStream stream;
  stream.experiment = "trial_" + std::to_string(index);
  stream.group = trial.genotype;
  stream.camera = camera;
  stream.fnum = angles.fnum;
  stream.traces = angles.values;
  stream.fps = kFps;
  return stream;
}

// x, y (pixels) of the right side's 19 joints as camera `id` sees them; NaN where the rig says it
// does not see the joint.
FeatureStream PixelStream(const Trial& trial, int index, const RigSetup& setup, const CameraGroup& cameras,
                          int id) {
  const Camera& camera = *cameras.Find(id);
  const int c = setup.rig.CameraIndex(id);
  const int half = setup.skeleton.num_joints() / 2;
  const int frames = static_cast<int>(trial.keypoints.size());
  FeatureStream stream;
  stream.experiment = "trial_" + std::to_string(index);
  stream.group = trial.genotype;
  stream.camera = id;
  stream.fps = kFps;
  stream.traces = Eigen::ArrayXXd::Constant(frames, 2 * half, std::nan(""));
  for (int f = 0; f < frames; ++f) {
    stream.fnum.push_back(f);
    for (int j = 0; j < half; ++j) {
      if (!setup.visible(c, j)) continue;
      const Eigen::Vector2d pixel = camera.Project(trial.keypoints[f][j]);
      stream.traces(f, 2 * j) = pixel.x();
      stream.traces(f, 2 * j + 1) = pixel.y();
    }
  }
  return stream;
}

// Frame-weighted mean over regions of (share of the region's most common camera - 1/3) / (2/3):
// 0 when every region mixes the three cameras evenly, 1 when each holds one camera only.
double CameraEnrichment(const std::vector<FeatureStream>& streams, const EmbedResult& result) {
  std::map<int, std::map<int, long>> counts;  // region -> camera -> frames
  for (std::size_t s = 0; s < streams.size(); ++s) {
    for (const int region : result.placements[s].regions) {
      if (region > 0) ++counts[region][streams[s].camera];
    }
  }
  const double chance = 1.0 / static_cast<double>(kCameras.size());
  double weighted = 0.0;
  long total = 0;
  for (const auto& [region, by_camera] : counts) {
    long frames = 0, most = 0;
    for (const auto& [camera, n] : by_camera) {
      frames += n;
      most = std::max(most, n);
    }
    weighted += frames * ((static_cast<double>(most) / frames - chance) / (1.0 - chance));
    total += frames;
  }
  return total > 0 ? weighted / total : std::nan("");
}

// Of the stimulation frames, the share whose nearest frame on the map from another fly (another
// trial) does the same behaviour, and the share expected by chance (the other flies' behaviour
// mix). A map that only kept flies apart would score near chance, however pure its regions.
std::pair<double, double> CrossFlyAgreement(const std::vector<Trial>& trials, const EmbedResult& map) {
  std::vector<Eigen::Vector2d> where;
  std::vector<int> trial_of, behaviour_of;
  for (std::size_t s = 0; s < trials.size(); ++s) {
    for (int f = 0; f < kFrames; ++f) {
      where.push_back(map.placements[s].positions.row(f).transpose());
      trial_of.push_back(static_cast<int>(s));
      behaviour_of.push_back(static_cast<int>(trials[s].labels[f].behaviour));
    }
  }
  std::array<long, kNumBehaviours> totals{};
  for (const int b : behaviour_of) ++totals[b];
  long same = 0, queries = 0;
  double chance = 0.0;
  for (std::size_t i = 0; i < where.size(); ++i) {
    const auto& label = trials[trial_of[i]].labels[i % kFrames];
    if (!label.stimulation) continue;
    double best = std::numeric_limits<double>::infinity();
    std::size_t nearest = i;
    for (std::size_t j = 0; j < where.size(); ++j) {
      if (trial_of[j] == trial_of[i]) continue;
      const double d = (where[j] - where[i]).squaredNorm();
      if (d < best) best = d, nearest = j;
    }
    ++queries;
    same += behaviour_of[nearest] == behaviour_of[i];
    long own = 0;  // the query fly's own frames of this behaviour are not candidates
    for (int f = 0; f < kFrames; ++f) own += behaviour_of[trial_of[i] * kFrames + f] == behaviour_of[i];
    chance +=
        static_cast<double>(totals[behaviour_of[i]] - own) / static_cast<double>(where.size() - kFrames);
  }
  return {static_cast<double>(same) / std::max(1L, queries), chance / std::max(1L, queries)};
}

// Writes a CSR matrix as three .npy files: {prefix}_indptr (int64), _indices (int32), `values_name`.
void WriteCsr(const fs::path& dir, const std::string& prefix, const std::string& values_name,
              const std::vector<std::int64_t>& indptr, const std::vector<std::int32_t>& indices,
              const std::vector<double>& values) {
  WriteNpy(dir / (prefix + "_indptr.npy"), {indptr.size()}, indptr.data());
  WriteNpy(dir / (prefix + "_indices.npy"), {indices.size()}, indices.data());
  WriteNpy(dir / (prefix + "_" + values_name + ".npy"), {values.size()}, values.data());
}

// The kNN graph as CSR of squared KL divergences, each row sorted by column.
void WriteNeighbours(const fs::path& dir, const Neighbours& nn) {
  std::vector<std::int64_t> indptr = {0};
  std::vector<std::int32_t> indices;
  std::vector<double> values;
  std::vector<std::pair<int, double>> row;
  for (Eigen::Index i = 0; i < nn.index.rows(); ++i) {
    row.clear();
    for (Eigen::Index k = 0; k < nn.index.cols(); ++k) row.emplace_back(nn.index(i, k), nn.distance(i, k));
    std::sort(row.begin(), row.end());
    for (const auto& [j, d] : row) {
      indices.push_back(j);
      values.push_back(d * d);
    }
    indptr.push_back(static_cast<std::int64_t>(indices.size()));
  }
  WriteCsr(dir, "knn", "sqdist", indptr, indices, values);
}

struct Args {
  fs::path out;
  int flies = 12;
  int threads = 2;
};

bool ParseArgs(int argc, char** argv, Args& args) {
  if (argc < 2) return false;
  args.out = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--flies") {
      args.flies = std::atoi(argv[i + 1]);
    } else if (flag == "--threads") {
      args.threads = std::atoi(argv[i + 1]);
    } else {
      return false;
    }
  }
  return argc % 2 == 0 && args.flies >= 3 && args.flies % 3 == 0 && args.threads >= 1;
}

// Tells on stderr which stage of BuildMap starts, and when.
EmbedProgress Progress(const std::string& name) {
  const Clock::time_point start = Clock::now();
  return [name, start](const std::string& stage, std::int64_t done, std::int64_t) {
    if (done == 0) std::fprintf(stderr, "[%s %6.1f s] %s\n", name.c_str(), Since(start), stage.c_str());
  };
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, args)) {
    std::fprintf(stderr, "usage: df3d_embed_bench OUT_DIR [--flies N (multiple of 3)] [--threads T]\n");
    return 2;
  }
  fs::create_directories(args.out);
  const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  const Skeleton& skeleton = setup.skeleton;

  // a. Trials and their angle streams.
  auto start = Clock::now();
  std::vector<Trial> trials;
  std::vector<FeatureStream> streams;
  for (int i = 0; i < args.flies; ++i) {
    trials.push_back(MakeTrial(setup, i));
    streams.push_back(AngleStream(trials.back(), i, skeleton, 1000 + i));
  }
  const double seconds_synth = Since(start);
  std::array<long, kNumBehaviours> stimulated{};
  for (const Trial& t : trials) {
    for (const auto& label : t.labels) stimulated[static_cast<int>(label.behaviour)] += label.stimulation;
  }
  std::printf("## a. synthetic trials\n");
  std::printf("| %-6s | %-7s | %-8s | %-16s | %-16s | %-16s | %-8s |\n", "trials", "frames", "features",
              "stim. backward", "stim. groom", "stim. forward", "seconds");
  std::printf("| %6d | %7d | %8ld | %16ld | %16ld | %16ld | %8.2f |\n\n", args.flies, args.flies * kFrames,
              static_cast<long>(streams[0].traces.cols()), stimulated[1], stimulated[2], stimulated[0],
              seconds_synth);

  // b. t-SNE of the first 10,000 frames, phase by phase.
  const int n = std::min(kTsneFrames, args.flies * kFrames);
  const auto total_start = Clock::now();
  start = total_start;
  const EmbedOptions defaults;
  Spectra x;  // the first n frames' spectra, trial after trial
  for (std::size_t s = 0; s < streams.size() && static_cast<int>(s) * kFrames < n; ++s) {
    const Spectra spectra = StreamSpectra(streams[s], defaults.wavelet, args.threads);
    if (x.size() == 0) x.resize(n, spectra.cols());
    const int first = static_cast<int>(s) * kFrames, rows = std::min<int>(kFrames, n - first);
    x.middleRows(first, rows) = spectra.topRows(rows);
  }
  const double seconds_wavelets = Since(start);
  start = Clock::now();
  NeighbourOptions nn_options;
  nn_options.k = std::min(n - 1, static_cast<int>(3.0 * defaults.perplexity + 1));  // sklearn's: 106
  nn_options.exclude_self = true;
  nn_options.threads = args.threads;
  const Neighbours nn = KlNeighbours(x, x, nn_options);
  const double seconds_neighbours = Since(start);
  start = Clock::now();
  const SparseAffinities p =
      JointAffinities(nn, ConditionalAffinities(nn, defaults.perplexity, args.threads), args.threads);
  const double seconds_affinities = Since(start);
  start = Clock::now();
  TsneOptions tsne;
  tsne.threads = args.threads;
  TsneReport report;
  const Embedding y = RunTsne(p, tsne, {}, &report);
  const double seconds_tsne = Since(start);
  const double seconds_total = Since(total_start);
  const double exact_kl = ExactKlDivergence(p, y, args.threads);

  WriteNeighbours(args.out, nn);
  const std::vector<std::int32_t> p_cols(p.col.begin(), p.col.end());
  WriteCsr(args.out, "p", "values", p.row_start, p_cols, p.value);
  WriteNpy(args.out / "df3d_embedding.npy", {static_cast<std::size_t>(n), 2}, y.data());
  if (FILE* json = std::fopen((args.out / "df3d_times.json").c_str(), "w")) {
    std::fprintf(json,
                 "{\"frames\": %d, \"threads\": %d, \"neighbours\": %d, \"seconds_wavelets\": %.4f, "
                 "\"seconds_neighbours\": %.4f, \"seconds_affinities\": %.4f, \"seconds_tsne\": %.4f, "
                 "\"seconds_total\": %.4f, \"kl_reported\": %.6f, \"kl_exact\": %.6f}\n",
                 n, args.threads, nn_options.k, seconds_wavelets, seconds_neighbours, seconds_affinities,
                 seconds_tsne, seconds_total, report.kl_divergence, exact_kl);
    std::fclose(json);
  }
  std::printf("## b. t-SNE of %d frames (k = %d, perplexity %.0f, %d threads)\n", n, nn_options.k,
              defaults.perplexity, args.threads);
  std::printf("| %-22s | %9s | %8s |\n", "phase", "seconds", "share");
  const std::array<std::pair<const char*, double>, 4> phases = {{{"wavelets", seconds_wavelets},
                                                                 {"KL neighbours", seconds_neighbours},
                                                                 {"affinities (P)", seconds_affinities},
                                                                 {"t-SNE (1000 iter.)", seconds_tsne}}};
  for (const auto& [name, s] : phases)
    std::printf("| %-22s | %9.2f | %7.1f%% |\n", name, s, 100.0 * s / seconds_total);
  std::printf("| %-22s | %9.2f | %7.1f%% |\n", "total", seconds_total, 100.0);
  std::printf("KL(P||Q): reported %.4f, exact %.4f (reported / exact %.4f)\n\n", report.kl_divergence,
              exact_kl, report.kl_divergence / exact_kl);

  // c. The whole pipeline on the angle streams, against the true behaviours.
  EmbedOptions options;
  options.threads = args.threads;
  start = Clock::now();
  const EmbedResult map = BuildMap(streams, options, Progress("3D map"));
  const double seconds_map = Since(start);
  std::map<int, std::array<long, kNumBehaviours>> by_region;  // region -> frames of each behaviour
  for (std::size_t s = 0; s < streams.size(); ++s) {
    for (int f = 0; f < kFrames; ++f) {
      const int region = map.placements[s].regions[f];
      if (region > 0) ++by_region[region][static_cast<int>(trials[s].labels[f].behaviour)];
    }
  }
  std::map<int, int> dominant;  // region -> its most common true behaviour
  for (const auto& [region, counts] : by_region)
    dominant[region] = static_cast<int>(std::max_element(counts.begin(), counts.end()) - counts.begin());
  std::array<long, kNumBehaviours> hits{}, frames{};
  long all_hits = 0;
  for (std::size_t s = 0; s < streams.size(); ++s) {
    for (int f = 0; f < kFrames; ++f) {
      const int region = map.placements[s].regions[f];
      const int truth = static_cast<int>(trials[s].labels[f].behaviour);
      const bool hit = region > 0 && dominant[region] == truth;
      all_hits += hit;
      if (!trials[s].labels[f].stimulation) continue;
      ++frames[truth];
      hits[truth] += hit;
    }
  }
  const EmbedReport& r = map.report;
  std::printf("## c. BuildMap on %zu trials (%lld frames, %d training frames, %d threads)\n", streams.size(),
              static_cast<long long>(r.frames), r.training_frames, args.threads);
  std::printf("| %-10s | %-9s | %-8s | %-6s | %-7s | %-8s | %-7s | %-7s | %-7s |\n", "wavelets", "sampling",
              "t-SNE", "reemb.", "density", "total s", "regions", "KL", "frames/s");
  std::printf("| %10.2f | %9.2f | %8.2f | %6.2f | %7.2f | %8.2f | %7d | %7.4f | %7.0f |\n",
              r.seconds_wavelets, r.seconds_sampling, r.seconds_tsne, r.seconds_reembed, r.seconds_density,
              seconds_map, r.regions, r.kl_divergence, static_cast<double>(r.frames) / seconds_map);
  std::printf("\n| %-36s | %8s | %28s |\n", "stimulation frames of", "frames", "in a region dominated by it");
  long stim_hits = 0, stim_frames = 0;
  for (const auto b : {synth::Behaviour::kBackward, synth::Behaviour::kGroom, synth::Behaviour::kForward}) {
    const int i = static_cast<int>(b);
    stim_hits += hits[i];
    stim_frames += frames[i];
    if (frames[i] > 0) {
      std::printf("| %-36s | %8ld | %27.1f%% |\n", synth::BehaviourName(b), frames[i],
                  100.0 * hits[i] / frames[i]);
    }
  }
  std::printf("| %-36s | %8ld | %27.1f%% |\n", "all (target >= 90%)", stim_frames,
              100.0 * stim_hits / std::max(1L, stim_frames));
  std::printf("| %-36s | %8lld | %27.1f%% |\n\n", "every frame, stimulated or not",
              static_cast<long long>(r.frames),
              100.0 * all_hits / std::max<double>(1, static_cast<double>(r.frames)));
  const auto [cross_fly, cross_chance] = CrossFlyAgreement(trials, map);
  std::printf(
      "Cross-fly: the nearest frame of another fly does the same behaviour for %.1f%% of the\n"
      "stimulation frames (chance %.1f%%).\n\n",
      100.0 * cross_fly, 100.0 * cross_chance);

  // d. 2D poses of cameras 1-3 against 3 noisy copies of the 3D angles.
  std::vector<FeatureStream> pixels, copies;
  for (int i = 0; i < args.flies; ++i) {
    const CameraGroup cameras = synth::TrueCameras(setup.rig, trials[i].seed);
    for (const int id : kCameras) {
      pixels.push_back(PixelStream(trials[i], i, setup, cameras, id));
      copies.push_back(AngleStream(trials[i], i, skeleton, 5000 + 10 * i + id, id));
    }
  }
  start = Clock::now();
  const EmbedResult map2d = BuildMap(pixels, options, Progress("2D map"));
  const double seconds_2d = Since(start);
  start = Clock::now();
  const EmbedResult map3d = BuildMap(copies, options, Progress("3D copies"));
  const double seconds_3d = Since(start);
  const double index_2d = CameraEnrichment(pixels, map2d), index_3d = CameraEnrichment(copies, map3d);
  std::printf(
      "## d. camera enrichment (0: cameras evenly mixed in every region, 1: one camera per region)\n");
  std::printf("| %-36s | %7s | %7s | %7s | %13s | %6s | %7s |\n", "features", "streams", "frames", "regions",
              "frames/region", "index", "seconds");
  const auto row = [](const char* name, const std::vector<FeatureStream>& in, const EmbedResult& result,
                      double index, double seconds) {
    const auto placed = static_cast<double>(result.report.frames);
    std::printf("| %-36s | %7zu | %7.0f | %7d | %13.1f | %6.3f | %7.2f |\n", name, in.size(), placed,
                result.report.regions, placed / std::max(1, result.report.regions), index, seconds);
  };
  row("2D pixels, 19 right joints, cam 1-3", pixels, map2d, index_2d, seconds_2d);
  row("3D angles, 3 noisy copies as cam 1-3", copies, map3d, index_3d, seconds_3d);
  std::printf("2D / 3D index: %.1fx (the paper: 2D maps are camera-enriched, 3D-angle maps are not)\n",
              index_2d / index_3d);
  return 0;
}
