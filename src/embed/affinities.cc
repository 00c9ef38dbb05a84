#include "df3d/embed/affinities.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cross_products.h"
#include "df3d/util/error.h"
#include "df3d/util/parallel.h"

namespace df3d {
namespace {

using RowMatrixD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr Eigen::Index kBlock = 48;  // queries per matrix product: with 64 references, in L2

}  // namespace

void NormaliseRows(Spectra& spectra) {
  spectra = spectra.cwiseMax(0.0f);
  for (Eigen::Index i = 0; i < spectra.rows(); ++i) {
    const double sum = spectra.row(i).cast<double>().sum();
    if (sum > 0.0) {
      spectra.row(i) /= static_cast<float>(sum);
    } else {
      spectra.row(i).setConstant(1.0f / static_cast<float>(spectra.cols()));
    }
  }
}

Spectra LogSpectra(const Spectra& spectra, double floor) {
  return spectra.cwiseMax(static_cast<float>(floor)).array().log().matrix();
}

Neighbours KlNeighbours(const Spectra& queries, const Spectra& references, const NeighbourOptions& options,
                        const Spectra* log_references) {
  if (queries.cols() != references.cols()) {
    ThrowInputError("spectra of {} values cannot be compared with spectra of {}", queries.cols(),
                    references.cols());
  }
  const Eigen::Index m = references.rows();
  const int k = static_cast<int>(std::min<Eigen::Index>(options.k, m - (options.exclude_self ? 1 : 0)));
  if (k < 1)
    ThrowInputError("need at least {} reference frames for neighbours, got {}", options.exclude_self ? 2 : 1,
                    m);
  // KL(a || b) = sum a log a - sum a log b: the second term for all pairs is one matrix product.
  const Spectra computed = log_references ? Spectra() : LogSpectra(references, options.floor);
  const Spectra& log_ref = log_references ? *log_references : computed;
  DF3D_CHECK(log_ref.rows() == m && log_ref.cols() == references.cols());
  Eigen::VectorXd self(queries.rows());
  for (Eigen::Index i = 0; i < queries.rows(); ++i) {
    double acc = 0.0;
    for (Eigen::Index d = 0; d < queries.cols(); ++d) {
      const double a = queries(i, d);
      if (a > 0.0) acc += a * std::log(std::max(a, options.floor));
    }
    self(i) = acc;
  }
  Neighbours result;
  result.index.resize(queries.rows(), k);
  result.distance.resize(queries.rows(), k);
  const std::size_t blocks = static_cast<std::size_t>((queries.rows() + kBlock - 1) / kBlock);
  const double bits = 1.0 / std::log(2.0);
  ParallelFor(blocks, options.threads, [&](std::size_t b) {
    const Eigen::Index begin = static_cast<Eigen::Index>(b) * kBlock;
    const Eigen::Index rows = std::min(kBlock, queries.rows() - begin);
    std::vector<float> cross(static_cast<std::size_t>(rows * m));
    CrossProducts(queries, begin, rows, log_ref, cross.data());
    // The k largest cross terms are the k smallest divergences: kept in a heap whose top is the
    // smallest kept (earlier references win ties).
    using Entry = std::pair<float, int>;
    const auto worse = [](const Entry& a, const Entry& c) {
      return a.first > c.first || (a.first == c.first && a.second < c.second);
    };
    std::vector<Entry> heap;
    for (Eigen::Index r = 0; r < rows; ++r) {
      const Eigen::Index i = begin + r;
      const float* row = &cross[static_cast<std::size_t>(r * m)];
      heap.clear();
      for (Eigen::Index j = 0; j < m; ++j) {
        if (options.exclude_self && j == i) continue;
        const Entry entry{row[j], static_cast<int>(j)};
        if (static_cast<int>(heap.size()) < k) {
          heap.push_back(entry);
          std::push_heap(heap.begin(), heap.end(), worse);
        } else if (entry.first > heap.front().first) {
          std::pop_heap(heap.begin(), heap.end(), worse);
          heap.back() = entry;
          std::push_heap(heap.begin(), heap.end(), worse);
        }
      }
      std::vector<std::pair<double, int>> found;
      found.reserve(heap.size());
      for (const Entry& e : heap) found.emplace_back(std::max(0.0, (self(i) - e.first) * bits), e.second);
      std::sort(found.begin(), found.end());
      for (int n = 0; n < k; ++n) {
        result.index(i, n) = found[n].second;
        result.distance(i, n) = found[n].first;
      }
    }
  });
  return result;
}

RowMatrixD ConditionalAffinities(const Neighbours& neighbours, double perplexity, int threads) {
  const Eigen::Index n = neighbours.distance.rows(), k = neighbours.distance.cols();
  if (!(perplexity > 0.0)) ThrowInputError("perplexity must be positive, got {}", perplexity);
  RowMatrixD p(n, k);
  const double target = std::log(std::min(perplexity, static_cast<double>(k)));
  ParallelFor(static_cast<std::size_t>(n), threads, [&](std::size_t row) {
    const Eigen::Index i = static_cast<Eigen::Index>(row);
    // Squared divergences, shifted by the smallest so that exp() cannot underflow everywhere.
    Eigen::ArrayXd d2 = neighbours.distance.row(i).transpose().array().square();
    d2 -= d2.minCoeff();
    double beta = 1.0, lo = 0.0, hi = std::numeric_limits<double>::infinity();
    Eigen::ArrayXd w(k);
    for (int step = 0; step < 200; ++step) {
      w = (-beta * d2).exp();
      const double sum = w.sum();
      const double entropy = std::log(sum) + beta * (w * d2).sum() / sum;
      const double error = entropy - target;
      if (std::abs(error) < 1e-5) break;
      if (error > 0.0) {  // too flat: sharpen
        lo = beta;
        beta = std::isinf(hi) ? beta * 2.0 : 0.5 * (beta + hi);
      } else {
        hi = beta;
        beta = 0.5 * (beta + lo);
      }
    }
    p.row(i) = (w / w.sum()).transpose();
  });
  return p;
}

SparseAffinities JointAffinities(const Neighbours& neighbours, const RowMatrixD& conditional) {
  const int n = static_cast<int>(neighbours.index.rows());
  const Eigen::Index k = neighbours.index.cols();
  // Each directed edge i->j with p(j|i), and its reverse j->i with the same value.
  struct Edge {
    int row, col;
    double value;
  };
  std::vector<Edge> edges;
  edges.reserve(static_cast<std::size_t>(2 * n * k));
  for (int i = 0; i < n; ++i) {
    for (Eigen::Index e = 0; e < k; ++e) {
      const int j = neighbours.index(i, e);
      DF3D_CHECK(j >= 0 && j < n);
      if (j == i) continue;
      edges.push_back({i, j, conditional(i, e)});
      edges.push_back({j, i, conditional(i, e)});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Edge& a, const Edge& b) { return a.row < b.row || (a.row == b.row && a.col < b.col); });
  SparseAffinities p;
  p.n = n;
  p.row_start.assign(n + 1, 0);
  double total = 0.0;
  for (std::size_t e = 0; e < edges.size();) {
    std::size_t f = e;
    double sum = 0.0;
    while (f < edges.size() && edges[f].row == edges[e].row && edges[f].col == edges[e].col)
      sum += edges[f++].value;
    p.col.push_back(edges[e].col);
    p.value.push_back(sum);
    ++p.row_start[edges[e].row + 1];
    total += sum;
    e = f;
  }
  for (int i = 0; i < n; ++i) p.row_start[i + 1] += p.row_start[i];
  for (double& v : p.value) v /= std::max(total, 1e-300);
  return p;
}

}  // namespace df3d
