// The matrix product behind KL neighbours: every query spectrum against every reference's
// log-spectrum, C = A B^T in single precision. Both sides are packed in tiles (4 references or
// 3 queries, their values interleaved 8 at a time, zero-padded to whole tiles and to a multiple
// of 8 values), so the register-blocked kernel (3 x 4 products at a time, 8 lanes) reads two
// sequential streams and has no leftovers. The kernel is compiled for x86-64-v3 (AVX2 + FMA) and
// for the baseline, the better one picked when the program starts. Private to the embed module.
#pragma once

#include <vector>

#include "df3d/embed/affinities.h"

namespace df3d {

// Rows of a matrix in tiles of `tile` rows: tile t holds, for every 8 values d..d+7, the 8 values
// of each of its rows in turn.
class PackedRows {
 public:
  explicit PackedRows(int tile) : tile_(tile) {}
  // Packs rows [first, first + count) of `m`.
  void Pack(const Spectra& m, Eigen::Index first, Eigen::Index count);
  int tile() const { return tile_; }
  Eigen::Index rows() const { return rows_; }
  Eigen::Index tiles() const { return (rows_ + tile_ - 1) / tile_; }
  Eigen::Index padded_dims() const { return padded_dims_; }
  const float* Tile(Eigen::Index t) const {
    return &values_[static_cast<std::size_t>(t * tile_ * padded_dims_)];
  }

 private:
  int tile_;
  Eigen::Index rows_ = 0, padded_dims_ = 0;
  std::vector<float> values_;
};

constexpr int kQueryTile = 3, kReferenceTile = 4;  // the kernel's tiles

// out[q * references.rows() + r] = query q . reference r, for the packed rows of each side
// (tiles of kQueryTile queries, of kReferenceTile references).
void CrossProducts(const PackedRows& queries, const PackedRows& references, float* out);

}  // namespace df3d
