// Behaviour maps (Berman et al. 2014, MotionMapper; the paper's "Unsupervised behavioral
// classification"): wavelet spectra of pose features, t-SNE of an importance-sampled training set
// with KL divergences between spectra, every other frame re-embedded out of sample, a density on
// a grid and its watershed regions. In memory; the CLI reads and writes the files.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "df3d/embed/affinities.h"
#include "df3d/embed/density.h"
#include "df3d/embed/tsne.h"
#include "df3d/embed/wavelet.h"

namespace df3d {

// The features of one recording (or of one camera of it): frames x features, NaN where unknown.
struct FeatureStream {
  std::string experiment;  // as given on the command line
  std::string group;       // e.g. the genotype; maps are drawn per group
  int camera = -1;         // 2D features: the camera they come from; -1 for 3D angles
  std::vector<int> fnum;
  Eigen::ArrayXXd traces;
  double fps = 100.0;
};

struct EmbedOptions {
  WaveletOptions wavelet;     // Morlet transform: omega0 5, 25 frequencies over 5-50 Hz
  double perplexity = 35.0;   // t-SNE's, and the re-embedding's
  int training_size = 10000;  // frames in the t-SNE training set; all frames if there are fewer
  int pool_frames = 20000;    // importance sampling: consecutive recordings pooled to this many frames,
  int pool_samples = 2000;    //   this many of them embedded to find the pool's behaviours,
  int min_per_region = 10;    //   and at least this many frames kept of each (rare behaviours stay)
  int chunk_frames = 8192;    // frames re-embedded at a time (bounds memory)
  TsneOptions tsne;           // optimiser settings (iterations 1000, exaggeration 12 for 250)
  DensityOptions density;     // 1000 x 1000 grid, sigma 10 px
  std::uint64_t seed = 1;     // sampling and t-SNE initialisation
  int threads = 0;            // 0 = every core
};

// What a map needs to place new recordings on it (`df3d embed --apply`).
struct BehaviourMap {
  int features = 0;        // traces per frame
  WaveletOptions wavelet;  // the transform the map was made with
  double perplexity = 35.0;
  Spectra training;  // training frames' spectra (rows sum to 1)
  Embedding training_positions;
  GridFrame frame;
  Eigen::ArrayXXd density;  // on the grid, sums to 1
  Eigen::ArrayXXi regions;  // watershed regions 1..R on the grid
};

struct StreamPlacement {
  Embedding positions;       // frames x 2; NaN for frames without any data
  std::vector<int> regions;  // per frame, 1..R; 0 for frames without any data
};

struct EmbedReport {
  std::int64_t frames = 0;  // frames placed
  std::int64_t frames_without_data = 0;
  int training_frames = 0;
  int regions = 0;
  double kl_divergence = 0.0;  // of the training set's t-SNE
  double seconds_wavelets = 0.0, seconds_sampling = 0.0, seconds_tsne = 0.0, seconds_reembed = 0.0,
         seconds_density = 0.0;
};

struct EmbedResult {
  BehaviourMap map;
  std::vector<StreamPlacement> placements;  // one per stream, in order
  EmbedReport report;
};

// `progress(stage, done, total)`: a stage starts ("sampling", "t-SNE", "re-embedding", "density")
// with done = 0, and the re-embedding tells how many of the `total` frames it places (those not in
// the training set) are placed as it goes.
using EmbedProgress = std::function<void(const std::string& stage, std::int64_t done, std::int64_t total)>;

// A new map from `streams` (all with the same number of features). Throws InputError for no
// streams, mismatched features, fewer frames with data than t-SNE needs (10), or bad options.
EmbedResult BuildMap(const std::vector<FeatureStream>& streams, const EmbedOptions& options,
                     const EmbedProgress& progress = {});

// Places `streams` on an existing map; regions are those of the map's grid.
EmbedResult ApplyMap(const BehaviourMap& map, const std::vector<FeatureStream>& streams,
                     const EmbedOptions& options, const EmbedProgress& progress = {});

// Wavelet spectra of a stream with rows normalised to 1.
Spectra StreamSpectra(const FeatureStream& stream, const WaveletOptions& wavelet, int threads);

}  // namespace df3d
