#include "df3d/embed/affinities.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>

#include "cross_products.h"
#include "df3d/util/error.h"
#include "df3d/util/parallel.h"

namespace df3d {
namespace {

using RowMatrixD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr Eigen::Index kBlock = 48;  // queries per matrix product: with 64 references, in L2

// The k largest of row[0, m), skipping row[skip], into `heap` (in heap order, its front the
// smallest kept; earlier entries win ties). A bound first: if T is the k-th largest of the
// maxima of chunks of 16, k chunks hold a value >= T, so no value below T is among the k
// largest. Only the few chunks reaching T are then looked at.
void SelectLargest(const float* row, Eigen::Index m, int k, Eigen::Index skip,
                   std::vector<std::pair<float, int>>& heap, std::vector<float>& maxima,
                   std::vector<float>& order) {
  using Entry = std::pair<float, int>;
  using F16 = float __attribute__((vector_size(64)));
  constexpr Eigen::Index kChunk = 16;
  const auto worse = [](const Entry& a, const Entry& c) {
    return a.first > c.first || (a.first == c.first && a.second < c.second);
  };
  const Eigen::Index chunks = m / kChunk;
  maxima.resize(static_cast<std::size_t>(chunks));
  for (Eigen::Index c = 0; c < chunks; ++c) {
    F16 v;
    std::memcpy(&v, row + c * kChunk, sizeof(v));
    float top = v[0];
    for (int l = 1; l < kChunk; ++l) top = std::max(top, v[l]);
    maxima[c] = top;
  }
  if (skip >= 0 && skip / kChunk < chunks) {  // the skipped value may not count
    const Eigen::Index c = skip / kChunk;
    maxima[c] = -std::numeric_limits<float>::infinity();
    for (Eigen::Index j = c * kChunk; j < (c + 1) * kChunk; ++j) {
      if (j != skip) maxima[c] = std::max(maxima[c], row[j]);
    }
  }
  float bound = -std::numeric_limits<float>::infinity();
  if (chunks >= k) {
    order = maxima;
    std::nth_element(order.begin(), order.begin() + (k - 1), order.end(), std::greater<float>());
    bound = order[k - 1];
  }
  heap.clear();
  const auto offer = [&](Eigen::Index j) {
    if (j == skip || row[j] < bound) return;
    const Entry entry{row[j], static_cast<int>(j)};
    if (static_cast<int>(heap.size()) < k) {
      heap.push_back(entry);
      std::push_heap(heap.begin(), heap.end(), worse);
    } else if (entry.first > heap.front().first) {
      std::pop_heap(heap.begin(), heap.end(), worse);
      heap.back() = entry;
      std::push_heap(heap.begin(), heap.end(), worse);
    }
  };
  for (Eigen::Index c = 0; c < chunks; ++c) {
    if (maxima[c] < bound) continue;
    for (Eigen::Index j = c * kChunk; j < (c + 1) * kChunk; ++j) offer(j);
  }
  for (Eigen::Index j = chunks * kChunk; j < m; ++j) offer(j);
}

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

KlReferences::KlReferences(const Spectra& references, double floor)
    : rows_(references.rows()),
      dims_(references.cols()),
      floor_(floor),
      packed_(std::make_unique<PackedRows>(kReferenceTile)) {
  const Spectra log = references.cwiseMax(static_cast<float>(floor)).array().log().matrix();
  packed_->Pack(log, 0, log.rows());
}

KlReferences::~KlReferences() = default;
KlReferences::KlReferences(KlReferences&&) noexcept = default;
KlReferences& KlReferences::operator=(KlReferences&&) noexcept = default;

Neighbours KlNeighbours(const Spectra& queries, const Spectra& references, const NeighbourOptions& options) {
  if (queries.cols() != references.cols()) {
    ThrowInputError("spectra of {} values cannot be compared with spectra of {}", queries.cols(),
                    references.cols());
  }
  return KlNeighbours(queries, KlReferences(references, options.floor), options);
}

Neighbours KlNeighbours(const Spectra& queries, const KlReferences& references,
                        const NeighbourOptions& options) {
  if (queries.cols() != references.dims()) {
    ThrowInputError("spectra of {} values cannot be compared with spectra of {}", queries.cols(),
                    references.dims());
  }
  DF3D_CHECK(references.floor() == options.floor);
  const Eigen::Index m = references.rows();
  const int k = static_cast<int>(std::min<Eigen::Index>(options.k, m - (options.exclude_self ? 1 : 0)));
  if (k < 1)
    ThrowInputError("need at least {} reference frames for neighbours, got {}", options.exclude_self ? 2 : 1,
                    m);
  // KL(a || b) = sum a log a - sum a log b: the second term for all pairs is one matrix product.
  Neighbours result;
  result.index.resize(queries.rows(), k);
  result.distance.resize(queries.rows(), k);
  const std::size_t blocks = static_cast<std::size_t>((queries.rows() + kBlock - 1) / kBlock);
  const double bits = 1.0 / std::log(2.0);
  // One worker per thread, each taking the next block of queries, so that its buffers serve
  // every block it does (a block's products are megabytes: fresh pages each time would cost).
  const std::size_t workers = std::min<std::size_t>(ResolveThreads(options.threads), blocks);
  std::atomic<std::size_t> next_block{0};
  ParallelFor(workers, static_cast<int>(workers), [&](std::size_t) {
    std::vector<float> cross(static_cast<std::size_t>(kBlock * m));
    PackedRows block(kQueryTile);
    using Entry = std::pair<float, int>;
    std::vector<Entry> heap;
    std::vector<float> maxima, order;
    std::vector<std::pair<double, int>> found;  // the kept ones by divergence
    for (std::size_t b; (b = next_block.fetch_add(1)) < blocks;) {
      const Eigen::Index begin = static_cast<Eigen::Index>(b) * kBlock;
      const Eigen::Index rows = std::min(kBlock, queries.rows() - begin);
      block.Pack(queries, begin, rows);
      CrossProducts(block, references.packed(), cross.data());
      for (Eigen::Index r = 0; r < rows; ++r) {
        const Eigen::Index i = begin + r;
        // sum a log a of the query, 0 log 0 taken as 0 (an expression: no copy of the row).
        const auto a = queries.row(i).cast<double>().array();
        const double self = (a > 0.0).select(a * a.max(options.floor).log(), 0.0).sum();
        SelectLargest(&cross[static_cast<std::size_t>(r * m)], m, k, options.exclude_self ? i : -1, heap,
                      maxima, order);
        found.clear();
        for (const Entry& e : heap) found.emplace_back(std::max(0.0, (self - e.first) * bits), e.second);
        std::sort(found.begin(), found.end());
        for (int n = 0; n < k; ++n) {
          result.index(i, n) = found[n].second;
          result.distance(i, n) = found[n].first;
        }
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
      const double mean = (w * d2).sum() / sum;
      const double entropy = std::log(sum) + beta * mean;
      const double error = entropy - target;
      if (std::abs(error) < 1e-5) break;
      (error > 0.0 ? lo : hi) = beta;  // too flat: sharpen; too sharp: flatten
      // Newton's step (dH/dbeta = -beta Var(d2)) where it stays inside the bracket, else bisection:
      // a handful of steps instead of bisection's twenty or more.
      const double variance = (w * d2.square()).sum() / sum - mean * mean;
      double next = variance > 0.0 ? beta + error / (beta * variance) : -1.0;
      if (!(next > lo && next < hi)) next = std::isinf(hi) ? beta * 2.0 : 0.5 * (lo + hi);
      beta = next;
    }
    p.row(i) = (w / w.sum()).transpose();
  });
  return p;
}

SparseAffinities JointAffinities(const Neighbours& neighbours, const RowMatrixD& conditional, int threads) {
  const int n = static_cast<int>(neighbours.index.rows());
  const Eigen::Index k = neighbours.index.cols();
  // Each directed edge i->j with p(j|i) goes into row i and, reversed, into row j: rows are
  // bucketed by counting, then each is sorted by column and its pairs (i->j met from both
  // ends) merged.
  std::vector<std::int64_t> start(n + 1, 0);
  for (int i = 0; i < n; ++i) {
    for (Eigen::Index e = 0; e < k; ++e) {
      const int j = neighbours.index(i, e);
      DF3D_CHECK(j >= 0 && j < n);
      if (j == i) continue;
      ++start[i + 1];
      ++start[j + 1];
    }
  }
  for (int i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::pair<int, double>> edges(static_cast<std::size_t>(start[n]));
  std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
  for (int i = 0; i < n; ++i) {
    for (Eigen::Index e = 0; e < k; ++e) {
      const int j = neighbours.index(i, e);
      if (j == i) continue;
      edges[fill[i]++] = {j, conditional(i, e)};
      edges[fill[j]++] = {i, conditional(i, e)};
    }
  }
  std::vector<std::int64_t> kept(n, 0);  // distinct columns per row
  ParallelFor(static_cast<std::size_t>(n), threads, [&](std::size_t row) {
    const auto begin = edges.begin() + start[row], end = edges.begin() + start[row + 1];
    std::sort(begin, end, [](const auto& a, const auto& b) { return a.first < b.first; });
    auto out = begin;
    for (auto e = begin; e != end; ++out) {
      *out = *e++;
      while (e != end && e->first == out->first) out->second += (e++)->second;
    }
    kept[row] = out - begin;
  });
  SparseAffinities p;
  p.n = n;
  p.row_start.assign(n + 1, 0);
  for (int i = 0; i < n; ++i) p.row_start[i + 1] = p.row_start[i] + kept[i];
  p.col.resize(static_cast<std::size_t>(p.row_start[n]));
  p.value.resize(p.col.size());
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    for (std::int64_t e = 0; e < kept[i]; ++e) {
      const auto& [col, value] = edges[static_cast<std::size_t>(start[i] + e)];
      p.col[static_cast<std::size_t>(p.row_start[i] + e)] = col;
      p.value[static_cast<std::size_t>(p.row_start[i] + e)] = value;
      total += value;
    }
  }
  for (double& v : p.value) v /= std::max(total, 1e-300);
  return p;
}

}  // namespace df3d
