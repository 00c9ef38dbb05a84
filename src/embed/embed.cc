#include "df3d/embed/embed.h"

#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "df3d/embed/reembed.h"
#include "df3d/embed/watershed.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// A frame of a stream: (stream, row).
struct FrameRef {
  int stream;
  int row;
};

void CheckStreams(const std::vector<FeatureStream>& streams, int features) {
  if (streams.empty()) ThrowInputError("embed: no recordings to embed");
  for (const FeatureStream& s : streams) {
    if (s.traces.cols() != features) {
      ThrowInputError("{}: {} features per frame, but {} expected (every recording must have the same)",
                      s.experiment, s.traces.cols(), features);
    }
    if (s.traces.rows() < 2)
      ThrowInputError("{}: {} frames, at least 2 needed", s.experiment, s.traces.rows());
    if (static_cast<Eigen::Index>(s.fnum.size()) != s.traces.rows()) {
      ThrowInputError("{}: {} frame numbers for {} frames", s.experiment, s.fnum.size(), s.traces.rows());
    }
    if (!(s.fps > 0.0)) ThrowInputError("{}: frame rate {} is not positive", s.experiment, s.fps);
  }
}

// The top two principal axes of `x`'s rows, as the starting layout of t-SNE (scaled to a standard
// deviation of 1e-4, as sklearn's "pca" initialisation). A randomised range finder (Halko et al.
// 2011: 12 random directions, 4 power iterations, from a fixed seed) in single precision: the
// centred data are never formed, and each step is one pass over the spectra.
Embedding PcaStart(const Spectra& x) {
  constexpr int kDirections = 12, kPowerIterations = 4;
  const Eigen::RowVectorXf mean = x.cast<double>().colwise().mean().cast<float>();
  const auto centred_times = [&](const Eigen::MatrixXf& m) {  // (x - 1 mean) m
    Eigen::MatrixXf r = x * m;
    r.rowwise() -= mean * m;
    return r;
  };
  const auto centred_transpose_times = [&](const Eigen::MatrixXf& m) {  // (x - 1 mean)^T m
    Eigen::MatrixXf r = x.transpose() * m;
    r -= mean.transpose() * m.colwise().sum();
    return r;
  };
  const auto orthonormal = [](const Eigen::MatrixXf& m) {
    const Eigen::HouseholderQR<Eigen::MatrixXf> qr(m);
    return Eigen::MatrixXf(qr.householderQ() * Eigen::MatrixXf::Identity(m.rows(), m.cols()));
  };
  DF3D_CHECK(x.rows() >= 2 && x.cols() >= 2);
  const int directions = static_cast<int>(std::min<Eigen::Index>({kDirections, x.rows(), x.cols()}));
  std::mt19937_64 random(1);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  const Eigen::MatrixXf omega =
      Eigen::MatrixXf::NullaryExpr(x.cols(), directions, [&] { return normal(random); });
  Eigen::MatrixXf q = orthonormal(centred_times(omega));
  for (int it = 0; it < kPowerIterations; ++it)
    q = orthonormal(centred_times(orthonormal(centred_transpose_times(q))));
  // x's range is (nearly) spanned by q: the axes are the right singular vectors of q^T x.
  const Eigen::MatrixXf b = centred_transpose_times(q).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXf> svd(b, Eigen::ComputeThinV);
  Eigen::MatrixXf v = svd.matrixV().leftCols(2);
  for (int c = 0; c < 2; ++c) {  // a deterministic sign: the largest component positive
    Eigen::Index largest;
    v.col(c).cwiseAbs().maxCoeff(&largest);
    if (v(largest, c) < 0) v.col(c) *= -1.0f;
  }
  Embedding y = centred_times(v).cast<double>();
  const double sd = std::sqrt((y.col(0).array() - y.col(0).mean()).square().mean());
  if (sd > 0.0) y *= 1e-4 / sd;
  return y;
}

Embedding TsneOf(const Spectra& spectra, const EmbedOptions& options, double* kl) {
  NeighbourOptions nn;
  nn.k = static_cast<int>(std::floor(3.0 * options.perplexity));
  nn.exclude_self = true;
  nn.threads = options.threads;
  const Neighbours neighbours = KlNeighbours(spectra, spectra, nn);
  const SparseAffinities p = JointAffinities(
      neighbours, ConditionalAffinities(neighbours, options.perplexity, options.threads), options.threads);
  TsneOptions tsne = options.tsne;
  tsne.seed = options.seed;
  tsne.threads = options.threads;
  TsneReport report;
  Embedding y = RunTsne(p, tsne, PcaStart(spectra), &report);
  if (kl) *kl = report.kl_divergence;
  return y;
}

// Regions of a small embedding, for the importance sampling (a coarse 200 px map).
std::vector<int> CoarseRegions(const Embedding& y) {
  DensityOptions coarse;
  coarse.grid = 200;
  coarse.sigma_px = 4.0;
  const GridFrame frame = FrameFor(y, coarse);
  const Eigen::ArrayXXi regions = Watershed(-PointDensity(y, frame, coarse));
  std::vector<int> out(y.rows());
  for (Eigen::Index i = 0; i < y.rows(); ++i) out[i] = regions(frame.Row(y(i, 1)), frame.Column(y(i, 0)));
  return out;
}

// A stream's spectra, computed when needed (holding every stream's at once would take 3.4 GB per
// million frames), with the time it took added up.
class SpectraSource {
 public:
  SpectraSource(const std::vector<FeatureStream>& streams, const WaveletOptions& wavelet, int threads)
      : streams_(streams), wavelet_(wavelet), threads_(threads) {}
  Spectra Of(int stream) {
    const auto start = Clock::now();
    Spectra s = StreamSpectra(streams_[stream], wavelet_, threads_);
    seconds_ += Since(start);
    return s;
  }
  double seconds() const { return seconds_; }

 private:
  const std::vector<FeatureStream>& streams_;
  WaveletOptions wavelet_;
  int threads_;
  double seconds_ = 0.0;
};

struct TrainingSet {
  std::vector<FrameRef> frames;
  std::vector<Eigen::RowVectorXf> rows;  // their spectra
};

// Every frame with data, when there are few enough.
TrainingSet AllFrames(const std::vector<std::vector<bool>>& has_data, SpectraSource& source) {
  TrainingSet training;
  for (int s = 0; s < static_cast<int>(has_data.size()); ++s) {
    const Spectra spectra = source.Of(s);
    for (int r = 0; r < static_cast<int>(has_data[s].size()); ++r) {
      if (!has_data[s][r]) continue;
      training.frames.push_back({s, r});
      training.rows.push_back(spectra.row(r));
    }
  }
  return training;
}

// MotionMapper's importance sampling: each pool of recordings is subsampled and embedded on its
// own, its behaviours found as watershed regions, and the pool's share of the training set drawn
// from every region in proportion to its size, with at least min_per_region frames from each.
TrainingSet SampleTraining(const std::vector<std::vector<bool>>& has_data, std::int64_t total,
                           const EmbedOptions& options, std::mt19937_64& random, SpectraSource& source) {
  TrainingSet training;
  std::vector<int> pool_streams;
  std::int64_t pool_frames = 0;
  const auto flush = [&](bool last) {
    if (pool_streams.empty() || (!last && pool_frames < options.pool_frames)) return;
    std::map<int, Spectra> spectra;
    std::vector<FrameRef> pool;
    for (const int s : pool_streams) {
      spectra[s] = source.Of(s);
      for (int r = 0; r < static_cast<int>(has_data[s].size()); ++r) {
        if (has_data[s][r]) pool.push_back({s, r});
      }
    }
    const int budget = std::max<int>(
        1, static_cast<int>(std::llround(static_cast<double>(options.training_size) * pool.size() / total)));
    std::shuffle(pool.begin(), pool.end(), random);
    // The pool's behaviours come from an embedding of at most pool_samples of its frames. A budget
    // that large needs no sampling by behaviour: it is all of them, topped up at random.
    const int samples = static_cast<int>(std::min<std::size_t>(pool.size(), options.pool_samples));
    std::vector<FrameRef> chosen;
    if (samples <= budget) {
      chosen.assign(pool.begin(), pool.begin() + std::min<std::size_t>(pool.size(), budget));
    } else {
      Spectra x(samples, spectra.begin()->second.cols());
      for (int i = 0; i < samples; ++i) x.row(i) = spectra[pool[i].stream].row(pool[i].row);
      EmbedOptions quick = options;
      quick.tsne.iterations = std::min(options.tsne.iterations, 500);
      const std::vector<int> region = CoarseRegions(TsneOf(x, quick, nullptr));
      std::map<int, std::vector<int>> members;
      for (int i = 0; i < samples; ++i) members[region[i]].push_back(i);
      // Every behaviour gets min_per_region frames (or all it has), the rest of the budget goes
      // in proportion to size; when the minimums alone exceed the budget, the budget is split
      // evenly between the behaviours instead, so the training set stays near training_size.
      int minimums = 0;
      for (const auto& [r, m] : members)
        minimums += std::min<int>(static_cast<int>(m.size()), options.min_per_region);
      const int floor_take =
          minimums > budget ? std::max(1, budget / static_cast<int>(members.size())) : options.min_per_region;
      const int rest = std::max(0, budget - std::min(minimums, budget));
      for (const auto& [r, m] : members) {
        const int share = static_cast<int>(std::llround(static_cast<double>(rest) * m.size() / samples));
        const int take = std::min(static_cast<int>(m.size()), floor_take + share);
        for (int i = 0; i < take; ++i) chosen.push_back(pool[m[i]]);  // the pool is shuffled
      }
    }
    for (const FrameRef& f : chosen) {
      training.frames.push_back(f);
      training.rows.push_back(spectra[f.stream].row(f.row));
    }
    pool_streams.clear();
    pool_frames = 0;
  };
  for (int s = 0; s < static_cast<int>(has_data.size()); ++s) {
    pool_streams.push_back(s);
    pool_frames += std::count(has_data[s].begin(), has_data[s].end(), true);
    flush(false);
  }
  flush(true);
  return training;
}

void Validate(const EmbedOptions& options) {
  if (!(options.perplexity >= 1.0))
    ThrowInputError("embed: perplexity {} must be at least 1", options.perplexity);
  if (options.training_size < 10)
    ThrowInputError("embed: training size {} must be at least 10", options.training_size);
  if (options.pool_samples < 10 || options.pool_frames < 1 || options.min_per_region < 0 ||
      options.chunk_frames < 1) {
    ThrowInputError(
        "embed: pool_samples >= 10, pool_frames >= 1, min_per_region >= 0, chunk_frames >= 1 expected");
  }
}

// Places frames on the map of `training` at its t-SNE's perplexity.
Reembedder MakeReembedder(const Spectra& training, const Embedding& positions, double perplexity,
                          int threads) {
  ReembedOptions reembed;
  reembed.perplexity = perplexity;
  reembed.neighbours = static_cast<int>(std::floor(3.0 * perplexity));
  reembed.threads = threads;
  return Reembedder(training, positions, reembed);
}

// Re-embeds every frame with data that has no position yet, chunk by chunk.
void PlaceRest(const Reembedder& reembedder, const std::vector<std::vector<bool>>& has_data,
               const EmbedOptions& options, SpectraSource& source, const EmbedProgress& progress,
               EmbedResult& result) {
  const std::int64_t total = result.report.frames - result.report.training_frames;
  std::int64_t done = 0;
  for (std::size_t s = 0; s < has_data.size(); ++s) {
    StreamPlacement& placement = result.placements[s];
    std::vector<int> rows;
    for (Eigen::Index r = 0; r < placement.positions.rows(); ++r) {
      if (has_data[s][r] && std::isnan(placement.positions(r, 0))) rows.push_back(static_cast<int>(r));
    }
    if (rows.empty()) continue;
    const Spectra spectra = source.Of(static_cast<int>(s));
    for (std::size_t begin = 0; begin < rows.size(); begin += options.chunk_frames) {
      const std::size_t end = std::min(rows.size(), begin + options.chunk_frames);
      Spectra chunk(end - begin, spectra.cols());
      for (std::size_t i = begin; i < end; ++i) chunk.row(i - begin) = spectra.row(rows[i]);
      const Embedding placed = reembedder.Place(chunk);
      for (std::size_t i = begin; i < end; ++i) placement.positions.row(rows[i]) = placed.row(i - begin);
      done += static_cast<std::int64_t>(end - begin);
      if (progress) progress("re-embedding", done, total);
    }
  }
}

void AssignRegions(const BehaviourMap& map, EmbedResult& result) {
  for (StreamPlacement& placement : result.placements) {
    placement.regions.assign(placement.positions.rows(), 0);
    for (Eigen::Index r = 0; r < placement.positions.rows(); ++r) {
      const double x = placement.positions(r, 0), y = placement.positions(r, 1);
      if (std::isnan(x)) continue;
      placement.regions[r] = map.regions(map.frame.Row(y), map.frame.Column(x));
    }
  }
}

// Which frames have any data, and empty placements for every stream.
std::vector<std::vector<bool>> FramesWithData(const std::vector<FeatureStream>& streams,
                                              EmbedResult& result) {
  std::vector<std::vector<bool>> has_data(streams.size());
  for (std::size_t s = 0; s < streams.size(); ++s) {
    const Eigen::ArrayXXd& t = streams[s].traces;
    has_data[s].resize(t.rows());
    for (Eigen::Index r = 0; r < t.rows(); ++r) has_data[s][r] = t.row(r).isFinite().any();
    StreamPlacement placement;
    placement.positions = Embedding::Constant(t.rows(), 2, std::nan(""));
    result.placements.push_back(std::move(placement));
    for (const bool b : has_data[s]) (b ? result.report.frames : result.report.frames_without_data) += 1;
  }
  return has_data;
}

}  // namespace

Spectra StreamSpectra(const FeatureStream& stream, const WaveletOptions& wavelet, int threads) {
  Spectra spectra = WaveletSpectra(stream.traces, stream.fps, wavelet, threads);
  NormaliseRows(spectra);
  return spectra;
}

EmbedResult BuildMap(const std::vector<FeatureStream>& streams, const EmbedOptions& options,
                     const EmbedProgress& progress) {
  Validate(options);
  CheckStreams(streams, streams.empty() ? 0 : static_cast<int>(streams[0].traces.cols()));
  EmbedResult result;
  const auto tell = [&](const char* stage) {
    if (progress) progress(stage, 0, result.report.frames);
  };
  const std::vector<std::vector<bool>> has_data = FramesWithData(streams, result);
  if (result.report.frames < 10) {
    ThrowInputError(
        "embed: {} frames with data in all recordings, at least 10 needed (are the angles all NaN?)",
        result.report.frames);
  }
  SpectraSource source(streams, options.wavelet, options.threads);

  auto start = Clock::now();
  tell("sampling");
  std::mt19937_64 random(options.seed);
  const TrainingSet training = result.report.frames <= options.training_size
                                   ? AllFrames(has_data, source)
                                   : SampleTraining(has_data, result.report.frames, options, random, source);
  result.report.seconds_sampling = Since(start) - source.seconds();

  start = Clock::now();
  tell("t-SNE");
  BehaviourMap& map = result.map;
  map.features = static_cast<int>(streams[0].traces.cols());
  map.wavelet = options.wavelet;
  map.perplexity = options.perplexity;
  map.training.resize(static_cast<Eigen::Index>(training.frames.size()), training.rows[0].size());
  for (std::size_t i = 0; i < training.rows.size(); ++i) map.training.row(i) = training.rows[i];
  map.training_positions = TsneOf(map.training, options, &result.report.kl_divergence);
  for (std::size_t i = 0; i < training.frames.size(); ++i) {
    const FrameRef& f = training.frames[i];
    result.placements[f.stream].positions.row(f.row) = map.training_positions.row(i);
  }
  result.report.training_frames = static_cast<int>(training.frames.size());
  result.report.seconds_tsne = Since(start);

  start = Clock::now();
  if (progress) progress("re-embedding", 0, result.report.frames - result.report.training_frames);
  const Reembedder reembedder =
      MakeReembedder(map.training, map.training_positions, options.perplexity, options.threads);
  const double wavelets_before = source.seconds();
  PlaceRest(reembedder, has_data, options, source, progress, result);
  result.report.seconds_reembed = Since(start) - (source.seconds() - wavelets_before);
  result.report.seconds_wavelets = source.seconds();

  start = Clock::now();
  tell("density");
  std::int64_t placed = 0;
  for (const auto& p : result.placements)
    placed += (p.positions.col(0).array() == p.positions.col(0).array()).count();
  Embedding all(placed, 2);
  Eigen::Index row = 0;
  for (const auto& p : result.placements) {
    for (Eigen::Index r = 0; r < p.positions.rows(); ++r) {
      if (!std::isnan(p.positions(r, 0))) all.row(row++) = p.positions.row(r);
    }
  }
  map.frame = FrameFor(all, options.density);
  map.density = PointDensity(all, map.frame, options.density);
  map.regions = Watershed(-map.density);
  result.report.regions = map.regions.maxCoeff();
  AssignRegions(map, result);
  result.report.seconds_density = Since(start);
  return result;
}

EmbedResult ApplyMap(const BehaviourMap& map, const std::vector<FeatureStream>& streams,
                     const EmbedOptions& options, const EmbedProgress& progress) {
  Validate(options);
  CheckStreams(streams, map.features);
  EmbedResult result;
  result.map = map;
  const std::vector<std::vector<bool>> has_data = FramesWithData(streams, result);
  SpectraSource source(streams, map.wavelet, options.threads);
  const auto start = Clock::now();
  if (progress) progress("re-embedding", 0, result.report.frames);
  const Reembedder reembedder =
      MakeReembedder(map.training, map.training_positions, map.perplexity, options.threads);
  PlaceRest(reembedder, has_data, options, source, progress, result);
  result.report.seconds_reembed = Since(start) - source.seconds();
  result.report.seconds_wavelets = source.seconds();
  result.report.regions = map.regions.maxCoeff();
  AssignRegions(map, result);
  return result;
}

}  // namespace df3d
