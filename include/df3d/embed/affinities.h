// Input similarities of t-SNE: Kullback-Leibler divergences between frames' wavelet spectra (as
// MotionMapper measures them), each frame's nearest neighbours, Gaussian affinities calibrated to
// a perplexity, and the symmetric joint probabilities P that t-SNE fits.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

namespace df3d {

class PackedRows;

// Every row of `spectra` is a probability distribution (non-negative, summing to 1).
// Row-major float storage keeps a frame's spectrum contiguous.
using Spectra = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The k nearest rows of a reference set for each query row.
struct Neighbours {
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> index;        // queries x k
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> distance;  // ascending
};

struct NeighbourOptions {
  int k = 105;                // neighbours per query (t-SNE uses 3 x perplexity)
  double floor = 1e-8;        // spectra are floored at this before the logarithm (KL of 0 is infinite)
  bool exclude_self = false;  // queries are the reference rows themselves: skip row i for query i
  int threads = 0;            // 0 = every core
};

// Normalises every row of `spectra` to sum 1 (negative values are clamped to 0 first). A row that
// sums to 0 (a frame without data) becomes uniform.
void NormaliseRows(Spectra& spectra);

// What KlNeighbours needs of the references, prepared once: their log-spectra log(max(s, floor)),
// packed for its matrix product. A caller that compares many batches of queries with the same
// references keeps one.
class KlReferences {
 public:
  KlReferences(const Spectra& references, double floor);
  ~KlReferences();
  KlReferences(KlReferences&&) noexcept;
  KlReferences& operator=(KlReferences&&) noexcept;

  Eigen::Index rows() const { return rows_; }
  Eigen::Index dims() const { return dims_; }
  double floor() const { return floor_; }
  const PackedRows& packed() const { return *packed_; }

 private:
  Eigen::Index rows_, dims_;
  double floor_;
  std::unique_ptr<PackedRows> packed_;
};

// D(i, j) = KL(query_i || reference_j) in bits, for a block of queries against every reference;
// the k smallest per query, computed blockwise (one matrix product per block) so memory stays
// O(block x references). k is clamped to the number of references (minus one with exclude_self).
// The references must have been prepared with options.floor.
Neighbours KlNeighbours(const Spectra& queries, const KlReferences& references,
                        const NeighbourOptions& options);
// The same, preparing the references for this call.
Neighbours KlNeighbours(const Spectra& queries, const Spectra& references, const NeighbourOptions& options);

// Conditional probabilities p(j|i) proportional to exp(-beta_i d_ij^2) over each row's neighbours,
// beta_i found by bisection so that the row's perplexity (exp of its entropy, in nats) equals
// `perplexity` (MotionMapper squares its divergences, as van der Maaten's tsne_d). Rows sum to 1.
Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> ConditionalAffinities(
    const Neighbours& neighbours, double perplexity, int threads = 0);

// Symmetric joint probabilities in compressed rows: p_ij = (p(j|i) + p(i|j)) / (2N), summing to 1.
struct SparseAffinities {
  int n = 0;
  std::vector<std::int64_t> row_start;  // n + 1 offsets into col/value
  std::vector<int> col;
  std::vector<double> value;
};
SparseAffinities JointAffinities(
    const Neighbours& neighbours,
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& conditional,
    int threads = 0);

}  // namespace df3d
