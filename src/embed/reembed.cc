#include "df3d/embed/reembed.h"

#include <algorithm>
#include <cmath>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "kernel_sums.h"

namespace df3d {

struct Reembedder::Field {
  KernelSums sums;
};

namespace {

// The part of the cost that depends on y: -sum_j p_j log K(y, y_j) + log Z(y), and its gradient;
// Z(y) = sum over all training frames of K(y, y_l), from the interpolated kernel sums.
double Cost(const Eigen::Vector2d& y, const Embedding& map, const int* index, const double* p, int k,
            const KernelSums& sums, Eigen::Vector2d* gradient) {
  double cost = 0.0;
  Eigen::Vector2d attract = Eigen::Vector2d::Zero();
  for (int n = 0; n < k; ++n) {
    const Eigen::Vector2d d = y - map.row(index[n]).transpose();
    const double kernel = 1.0 / (1.0 + d.squaredNorm());
    cost -= p[n] * std::log(kernel);
    attract += p[n] * kernel * d;
  }
  const Eigen::Vector4d s = sums.At(y.x(), y.y());
  const Eigen::Vector2d u = y - sums.centre();
  const double z = std::max((1.0 + u.squaredNorm()) * s(0) - 2.0 * u.dot(s.segment<2>(1)) + s(3), 1e-300);
  cost += std::log(z);
  if (gradient) *gradient = 2.0 * attract - 2.0 * (u * s(0) - s.segment<2>(1)) / z;
  return cost;
}

// Gradient descent with a backtracking line search from `start`; returns the final cost.
double Descend(Eigen::Vector2d& y, const Embedding& map, const int* index, const double* p, int k,
               const KernelSums& sums, int iterations) {
  Eigen::Vector2d gradient;
  double cost = Cost(y, map, index, p, k, sums, &gradient);
  double step = 1.0;
  for (int it = 0; it < iterations; ++it) {
    const double g2 = gradient.squaredNorm();
    if (g2 < 1e-16) break;
    bool moved = false;
    for (int tries = 0; tries < 30; ++tries) {
      const Eigen::Vector2d candidate = y - step * gradient;
      Eigen::Vector2d candidate_gradient;
      const double c = Cost(candidate, map, index, p, k, sums, &candidate_gradient);
      if (c <= cost - 1e-4 * step * g2) {
        y = candidate;
        cost = c;
        gradient = candidate_gradient;
        step *= 2.0;
        moved = true;
        break;
      }
      step *= 0.5;
    }
    if (!moved || step * std::sqrt(g2) < 1e-6) break;
  }
  return cost;
}

}  // namespace

Reembedder::Reembedder(const Spectra& training, Embedding map, const ReembedOptions& options)
    : map_(std::move(map)), options_(options) {
  if (training.rows() < 2 || training.rows() != map_.rows()) {
    ThrowInputError(
        "a map needs at least 2 training frames with a position each, got {} frames and {} positions",
        training.rows(), map_.rows());
  }
  training_ = std::make_unique<KlReferences>(training, NeighbourOptions().floor);
  InterpolationOptions interpolation;
  const double extent = (map_.colwise().maxCoeff() - map_.colwise().minCoeff()).maxCoeff();
  interpolation.margin = 0.1 * extent + 1.0;
  field_ = std::make_unique<Field>(Field{KernelSums(map_, interpolation, options.threads)});
}

Reembedder::~Reembedder() = default;

Embedding Reembedder::Place(const Spectra& frames) const {
  NeighbourOptions neighbour_options;
  neighbour_options.k = options_.neighbours;
  neighbour_options.threads = options_.threads;
  const Neighbours neighbours = KlNeighbours(frames, *training_, neighbour_options);
  const auto p = ConditionalAffinities(neighbours, options_.perplexity, options_.threads);
  const int k = static_cast<int>(neighbours.index.cols());
  Embedding placed(frames.rows(), 2);
  ParallelFor(static_cast<std::size_t>(frames.rows()), options_.threads, [&](std::size_t row) {
    const Eigen::Index i = static_cast<Eigen::Index>(row);
    const int* index = neighbours.index.row(i).data();
    const double* weights = p.row(i).data();
    // Two starts, as MotionMapper tries several: the closest training frame and the affinity-
    // weighted mean of the neighbours' positions; the lower final cost wins.
    Eigen::Vector2d nearest = map_.row(index[0]).transpose();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int n = 0; n < k; ++n) mean += weights[n] * map_.row(index[n]).transpose();
    const double a = Descend(nearest, map_, index, weights, k, field_->sums, options_.iterations);
    const double b = Descend(mean, map_, index, weights, k, field_->sums, options_.iterations);
    placed.row(i) = (a <= b ? nearest : mean).transpose();
  });
  return placed;
}

}  // namespace df3d
