// t-SNE (van der Maaten & Hinton 2008) that scales: sparse input affinities, and the repulsive
// forces by FFT-accelerated interpolation onto a regular grid (Linderman et al. 2019, FIt-SNE),
// O(N) per iteration. The optimiser is the usual one (early exaggeration, momentum, per-parameter
// gains), with the defaults of scikit-learn 1.2 so that results can be compared.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>

#include "df3d/embed/affinities.h"

namespace df3d {

using Embedding = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

struct TsneOptions {
  int iterations = 1000;  // in all, exaggeration phase included
  int exaggeration_iterations = 250;
  double early_exaggeration = 12.0;
  double learning_rate = 0.0;   // 0: max(N / early_exaggeration / 4, 50), sklearn's "auto"
  double momentum = 0.5;        // during exaggeration
  double final_momentum = 0.8;  // after it
  double min_gain = 0.01;
  // Interpolation: grid boxes are at most this wide (embedding units), at least min_boxes per
  // side, with `nodes` Lagrange nodes per box and side. With the exact near field below the grid
  // carries only the kernel's smooth tail, so boxes 3 units wide (FIt-SNE uses 1 unit and no
  // near field) are both faster and more accurate: on 10,000 frames (bench/tsne_bench) KL 1.137
  // against 1.154 with 1-unit boxes, in a third of the time.
  double box_width = 3.0;
  int min_boxes = 32;  // FIt-SNE: 50; fewer boxes, a wider exact near field while the map is small
  int nodes = 3;
  // After the exaggeration phase, the kernel's peak within this many boxes is summed exactly
  // (the grid alone gets local structure wrong; 0: grid only).
  double near_boxes = 2.0;
  std::uint64_t seed = 1;  // random initialisation when no initial embedding is given
  int threads = 0;         // 0 = every core
};

struct TsneReport {
  double kl_divergence = 0.0;  // final KL(P || Q), Q from the interpolated normalisation
  int iterations = 0;
  double seconds = 0.0;
};

// Embeds the N points of `p` in 2D. `initial` (N x 2) is used as given if it has N rows,
// otherwise points start at N(0, 1e-4^2) from `seed`. `progress(iteration)` is called every 50
// iterations when set.
Embedding RunTsne(const SparseAffinities& p, const TsneOptions& options, const Embedding& initial = {},
                  TsneReport* report = nullptr, const std::function<void(int)>& progress = {});

// KL(P || Q) of an embedding, Q normalised exactly over all pairs (O(N^2): tests and benches).
double ExactKlDivergence(const SparseAffinities& p, const Embedding& y, int threads = 0);

}  // namespace df3d
