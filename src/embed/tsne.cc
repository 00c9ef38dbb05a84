#include "df3d/embed/tsne.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <random>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "kernel_sums.h"
#include "vector_loops.h"

namespace df3d {
namespace {

InterpolationOptions Interpolation(const TsneOptions& options, double exaggeration) {
  InterpolationOptions o;
  o.near_boxes = exaggeration > 1.0 ? 0.0 : options.near_boxes;
  o.box_width = options.box_width;
  o.min_boxes = options.min_boxes;
  o.nodes = options.nodes;
  return o;
}

// What the gradient keeps from one iteration to the next: threads, FFT plans and buffers, made
// once (or when the grid's size changes) instead of at every iteration.
struct GradientWork {
  GradientWork(const TsneOptions& options, double exaggeration)
      : pool(options.threads),
        exaggerated(Interpolation(options, exaggeration), pool),
        plain(Interpolation(options, 1.0), pool) {}
  ThreadPool pool;
  GridConvolutionCache cache;
  KernelSums exaggerated, plain;  // the sums' buffers for each phase (the near field only in the second)
  Sums4 sums;
  Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor> y_float;
};

// The gradient of KL(exaggeration * P || Q) with respect to the embedding, and Q's normaliser Z.
// `p_float` is p.value in single precision.
double Gradient(const SparseAffinities& p, const std::vector<float>& p_float, const Embedding& y,
                double exaggeration, GradientWork& work, Embedding& gradient) {
  KernelSums& kernel_sums = exaggeration > 1.0 ? work.exaggerated : work.plain;
  kernel_sums.Build(y, &work.cache);
  Sums4& s = work.sums;
  kernel_sums.AtSources(s);
  const Eigen::Vector2d centre = kernel_sums.centre();
  const std::size_t n = static_cast<std::size_t>(p.n);
  // Z = sum over i != j of K(y_i, y_j); (1 + |a - b|^2) K2 = K turns the K2 sums into K sums.
  // Summed in a fixed number of parts, so that Z does not depend on the number of threads.
  constexpr std::size_t kParts = 32;
  std::array<double, kParts> part{};
  work.pool.For(kParts, [&](std::size_t c) {
    double acc = 0.0;
    for (std::size_t i = c * n / kParts; i < (c + 1) * n / kParts; ++i) {
      const double u = y(i, 0) - centre.x(), v = y(i, 1) - centre.y();
      acc += (1.0 + u * u + v * v) * s(i, 0) - 2.0 * (u * s(i, 1) + v * s(i, 2)) + s(i, 3);
    }
    part[c] = acc;
  });
  double z = 0.0;
  for (const double value : part) z += value;
  z = std::max(z - static_cast<double>(n), 1e-300);
  // The attraction in single precision: offsets between neighbours, and half the memory traffic.
  work.y_float = y.cast<float>();
  const auto& yf = work.y_float;
  work.pool.Range(n, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      double a[2];
      const std::int64_t first = p.row_start[i];
      AttractiveForce(yf.data(), &p.col[first], &p_float[first], p.row_start[i + 1] - first, yf(i, 0),
                      yf(i, 1), a);
      const double ax = a[0], ay = a[1];
      const double u = y(i, 0) - centre.x(), v = y(i, 1) - centre.y();
      const double rx = (u * s(i, 0) - s(i, 1)) / z, ry = (v * s(i, 0) - s(i, 2)) / z;
      gradient(i, 0) = 4.0 * (exaggeration * ax - rx);
      gradient(i, 1) = 4.0 * (exaggeration * ay - ry);
    }
  });
  return z;
}

double KlWithNormaliser(const SparseAffinities& p, const Embedding& y, double z) {
  double kl = 0.0;
  for (int i = 0; i < p.n; ++i) {
    for (std::int64_t e = p.row_start[i]; e < p.row_start[i + 1]; ++e) {
      const int j = p.col[e];
      if (p.value[e] <= 0.0) continue;
      const double d2 = (y.row(i) - y.row(j)).squaredNorm();
      const double q = 1.0 / ((1.0 + d2) * z);
      kl += p.value[e] * std::log(p.value[e] / std::max(q, 1e-300));
    }
  }
  return kl;
}

// sklearn's gradient descent: momentum, and per-parameter gains that grow while the gradient
// keeps its sign relative to the last update and shrink when it flips.
struct Descent {
  Embedding update, gains;
  explicit Descent(Eigen::Index n) : update(Embedding::Zero(n, 2)), gains(Embedding::Ones(n, 2)) {}
  void Step(Embedding& y, const Embedding& gradient, double momentum, double learning_rate, double min_gain,
            ThreadPool& pool) {
    pool.Range(static_cast<std::size_t>(y.rows()), [&](std::size_t begin, std::size_t end) {
      for (Eigen::Index i = static_cast<Eigen::Index>(begin); i < static_cast<Eigen::Index>(end); ++i) {
        for (int d = 0; d < 2; ++d) {
          double& g = gains(i, d);
          g = update(i, d) * gradient(i, d) < 0.0 ? g + 0.2 : g * 0.8;
          g = std::max(g, min_gain);
          update(i, d) = momentum * update(i, d) - learning_rate * g * gradient(i, d);
          y(i, d) += update(i, d);
        }
      }
    });
  }
};

}  // namespace

Embedding RunTsne(const SparseAffinities& p, const TsneOptions& options, const Embedding& initial,
                  TsneReport* report, const std::function<void(int)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (p.n < 2) ThrowInputError("t-SNE needs at least 2 points, got {}", p.n);
  DF3D_CHECK(static_cast<int>(p.row_start.size()) == p.n + 1);
  const double learning_rate = options.learning_rate > 0.0
                                   ? options.learning_rate
                                   : std::max(p.n / options.early_exaggeration / 4.0, 50.0);
  Embedding y(p.n, 2);
  if (initial.rows() == p.n) {
    y = initial;
  } else {
    std::mt19937_64 random(options.seed);
    std::normal_distribution<double> normal(0.0, 1e-4);
    for (Eigen::Index i = 0; i < y.size(); ++i) y.data()[i] = normal(random);
  }
  Embedding gradient(p.n, 2);
  const std::vector<float> p_float(p.value.begin(), p.value.end());
  GradientWork work(options, options.early_exaggeration);
  // Two phases as in sklearn, each starting with fresh momentum and gains.
  double z = 1.0;
  int iteration = 0;
  for (const bool exaggerated : {true, false}) {
    const int end =
        exaggerated ? std::min(options.exaggeration_iterations, options.iterations) : options.iterations;
    Descent descent(p.n);
    for (; iteration < end; ++iteration) {
      const double exaggeration = exaggerated ? options.early_exaggeration : 1.0;
      z = Gradient(p, p_float, y, exaggeration, work, gradient);
      descent.Step(y, gradient, exaggerated ? options.momentum : options.final_momentum, learning_rate,
                   options.min_gain, work.pool);
      if (progress && (iteration + 1) % 50 == 0) progress(iteration + 1);
    }
  }
  if (report) {
    // The normaliser of the final embedding, not of the one before the last step.
    z = Gradient(p, p_float, y, 1.0, work, gradient);
    report->kl_divergence = KlWithNormaliser(p, y, z);
    report->iterations = iteration;
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return y;
}

double ExactKlDivergence(const SparseAffinities& p, const Embedding& y, int threads) {
  const std::size_t n = static_cast<std::size_t>(p.n);
  std::vector<double> partial(n, 0.0);
  ParallelRange(n, threads, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      double acc = 0.0;
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        acc += 1.0 / (1.0 + (y.row(i) - y.row(j)).squaredNorm());
      }
      partial[i] = acc;
    }
  });
  double z = 0.0;
  for (const double v : partial) z += v;
  return KlWithNormaliser(p, y, z);
}

}  // namespace df3d
