#include "cross_products.h"

#include <algorithm>
#include <cstring>

#include "df3d/util/error.h"

namespace df3d {
namespace {

using V8 = float __attribute__((vector_size(32)));

// Eight floats from memory (no helper function: passing a V8 by value would change the ABI
// between the two builds of the kernel).
#define DF3D_LOAD8(dst, src) std::memcpy(&(dst), (src), sizeof(V8))
#define DF3D_TOTAL8(v) ((((v)[0] + (v)[1]) + ((v)[2] + (v)[3])) + (((v)[4] + (v)[5]) + ((v)[6] + (v)[7])))

constexpr Eigen::Index kLanes = 8;
constexpr Eigen::Index kReferenceChunk = 16;  // reference tiles kept in cache while the queries pass

// The 3 x 4 products of a query tile and a reference tile, `steps` groups of 8 values each, into
// t[query][reference].
__attribute__((target_clones("arch=x86-64-v3", "default"))) void Tile(const float* a, const float* b,
                                                                      Eigen::Index steps, float* t) {
  V8 c00 = {}, c01 = {}, c02 = {}, c03 = {}, c10 = {}, c11 = {}, c12 = {}, c13 = {}, c20 = {}, c21 = {},
     c22 = {}, c23 = {};
  for (Eigen::Index s = 0; s < steps; ++s, a += kQueryTile * kLanes, b += kReferenceTile * kLanes) {
    V8 x0, x1, x2, y;
    DF3D_LOAD8(x0, a);
    DF3D_LOAD8(x1, a + kLanes);
    DF3D_LOAD8(x2, a + 2 * kLanes);
    DF3D_LOAD8(y, b);
    c00 += x0 * y;
    c10 += x1 * y;
    c20 += x2 * y;
    DF3D_LOAD8(y, b + kLanes);
    c01 += x0 * y;
    c11 += x1 * y;
    c21 += x2 * y;
    DF3D_LOAD8(y, b + 2 * kLanes);
    c02 += x0 * y;
    c12 += x1 * y;
    c22 += x2 * y;
    DF3D_LOAD8(y, b + 3 * kLanes);
    c03 += x0 * y;
    c13 += x1 * y;
    c23 += x2 * y;
  }
  const float totals[kQueryTile * kReferenceTile] = {DF3D_TOTAL8(c00), DF3D_TOTAL8(c01), DF3D_TOTAL8(c02),
                                                     DF3D_TOTAL8(c03), DF3D_TOTAL8(c10), DF3D_TOTAL8(c11),
                                                     DF3D_TOTAL8(c12), DF3D_TOTAL8(c13), DF3D_TOTAL8(c20),
                                                     DF3D_TOTAL8(c21), DF3D_TOTAL8(c22), DF3D_TOTAL8(c23)};
  std::memcpy(t, totals, sizeof(totals));
}

}  // namespace

void PackedRows::Pack(const Spectra& m, Eigen::Index first, Eigen::Index count) {
  DF3D_CHECK(first >= 0 && count >= 0 && first + count <= m.rows());
  rows_ = count;
  const Eigen::Index dims = m.cols();
  padded_dims_ = (dims + kLanes - 1) / kLanes * kLanes;
  values_.assign(static_cast<std::size_t>(tiles() * tile_ * padded_dims_), 0.0f);
  for (Eigen::Index r = 0; r < count; ++r) {
    float* tile = &values_[static_cast<std::size_t>(r / tile_ * tile_ * padded_dims_)];
    const float* row = m.data() + (first + r) * dims;
    for (Eigen::Index d = 0; d < dims; ++d)
      tile[(d / kLanes * tile_ + r % tile_) * kLanes + d % kLanes] = row[d];
  }
}

void CrossProducts(const PackedRows& queries, const PackedRows& references, float* out) {
  DF3D_CHECK(queries.tile() == kQueryTile && references.tile() == kReferenceTile);
  DF3D_CHECK(queries.padded_dims() == references.padded_dims());
  const Eigen::Index steps = queries.padded_dims() / kLanes, m = references.rows(), n = queries.rows();
  float t[kQueryTile][kReferenceTile];
  for (Eigen::Index r0 = 0; r0 < references.tiles(); r0 += kReferenceChunk) {
    const Eigen::Index r_end = std::min(references.tiles(), r0 + kReferenceChunk);
    for (Eigen::Index qt = 0; qt < queries.tiles(); ++qt) {
      const Eigen::Index q_count = std::min<Eigen::Index>(kQueryTile, n - qt * kQueryTile);
      for (Eigen::Index rt = r0; rt < r_end; ++rt) {
        Tile(queries.Tile(qt), references.Tile(rt), steps, &t[0][0]);
        const Eigen::Index r_count = std::min<Eigen::Index>(kReferenceTile, m - rt * kReferenceTile);
        for (Eigen::Index i = 0; i < q_count; ++i)
          std::copy(t[i], t[i] + r_count, out + (qt * kQueryTile + i) * m + rt * kReferenceTile);
      }
    }
  }
}

}  // namespace df3d
