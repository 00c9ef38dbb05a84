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
constexpr Eigen::Index kReferenceChunk = 64;  // references kept in L2 while a block of queries passes

// One product a . b of `dims` values: the kernel's leftovers.
__attribute__((target_clones("arch=x86-64-v3", "default"))) float Dot(const float* a, const float* b,
                                                                      Eigen::Index dims) {
  const Eigen::Index vector_end = dims / kLanes * kLanes;
  V8 c = {};
  for (Eigen::Index d = 0; d < vector_end; d += kLanes) {
    V8 x, y;
    DF3D_LOAD8(x, a + d);
    DF3D_LOAD8(y, b + d);
    c += x * y;
  }
  float t = DF3D_TOTAL8(c);
  for (Eigen::Index d = vector_end; d < dims; ++d) t += a[d] * b[d];
  return t;
}

__attribute__((target_clones("arch=x86-64-v3", "default"))) void Kernel(const float* a, Eigen::Index qa,
                                                                        const float* b, Eigen::Index m,
                                                                        Eigen::Index dims, float* out,
                                                                        Eigen::Index out_stride) {
  const Eigen::Index stride = dims, vector_end = dims / kLanes * kLanes;
  for (Eigen::Index r0 = 0; r0 < m; r0 += kReferenceChunk) {
    const Eigen::Index r_end = std::min(m, r0 + kReferenceChunk);
    Eigen::Index q = 0;
    for (; q + 3 <= qa; q += 3) {
      const float* a0 = a + q * stride;
      const float* a1 = a0 + stride;
      const float* a2 = a1 + stride;
      Eigen::Index r = r0;
      for (; r + 4 <= r_end; r += 4) {
        const float* b0 = b + r * stride;
        const float* b1 = b0 + stride;
        const float* b2 = b1 + stride;
        const float* b3 = b2 + stride;
        V8 c00 = {}, c01 = {}, c02 = {}, c03 = {}, c10 = {}, c11 = {}, c12 = {}, c13 = {}, c20 = {}, c21 = {},
           c22 = {}, c23 = {};
        for (Eigen::Index d = 0; d < vector_end; d += kLanes) {
          V8 x0, x1, x2, y;
          DF3D_LOAD8(x0, a0 + d);
          DF3D_LOAD8(x1, a1 + d);
          DF3D_LOAD8(x2, a2 + d);
          DF3D_LOAD8(y, b0 + d);
          c00 += x0 * y;
          c10 += x1 * y;
          c20 += x2 * y;
          DF3D_LOAD8(y, b1 + d);
          c01 += x0 * y;
          c11 += x1 * y;
          c21 += x2 * y;
          DF3D_LOAD8(y, b2 + d);
          c02 += x0 * y;
          c12 += x1 * y;
          c22 += x2 * y;
          DF3D_LOAD8(y, b3 + d);
          c03 += x0 * y;
          c13 += x1 * y;
          c23 += x2 * y;
        }
        float t[3][4] = {{DF3D_TOTAL8(c00), DF3D_TOTAL8(c01), DF3D_TOTAL8(c02), DF3D_TOTAL8(c03)},
                         {DF3D_TOTAL8(c10), DF3D_TOTAL8(c11), DF3D_TOTAL8(c12), DF3D_TOTAL8(c13)},
                         {DF3D_TOTAL8(c20), DF3D_TOTAL8(c21), DF3D_TOTAL8(c22), DF3D_TOTAL8(c23)}};
        for (Eigen::Index d = vector_end; d < dims; ++d) {
          for (int i = 0; i < 3; ++i) {
            const float x = a0[i * stride + d];
            t[i][0] += x * b0[d], t[i][1] += x * b1[d], t[i][2] += x * b2[d], t[i][3] += x * b3[d];
          }
        }
        for (int i = 0; i < 3; ++i) std::copy(t[i], t[i] + 4, out + (q + i) * out_stride + r);
      }
      // The chunk's last references, one product at a time.
      for (; r < r_end; ++r) {
        for (int i = 0; i < 3; ++i)
          out[(q + i) * out_stride + r] = Dot(a0 + i * stride, b + r * stride, dims);
      }
    }
    // The last queries, likewise.
    for (; q < qa; ++q) {
      for (Eigen::Index r = r0; r < r_end; ++r)
        out[q * out_stride + r] = Dot(a + q * stride, b + r * stride, dims);
    }
  }
}

}  // namespace

void CrossProducts(const Spectra& a, Eigen::Index first, Eigen::Index count, const Spectra& b, float* out) {
  DF3D_CHECK(a.cols() == b.cols() && first >= 0 && count >= 0 && first + count <= a.rows());
  if (count == 0 || b.rows() == 0) return;
  Kernel(a.data() + first * a.cols(), count, b.data(), b.rows(), a.cols(), out, b.rows());
}

}  // namespace df3d
