#include "vector_loops.h"

#include <cstring>

namespace df3d {
namespace {

using V8 = float __attribute__((vector_size(32)));

// Eight floats from memory, and a vector's total (macros: passing a V8 by value would change
// the ABI between the two builds).
#define DF3D_LOAD8(dst, src) std::memcpy(&(dst), (src), sizeof(V8))
#define DF3D_TOTAL8(v)                                                       \
  (((double{(v)[0]} + double{(v)[1]}) + (double{(v)[2]} + double{(v)[3]})) + \
   ((double{(v)[4]} + double{(v)[5]}) + (double{(v)[6]} + double{(v)[7]})))

}  // namespace

__attribute__((target_clones("arch=x86-64-v3", "default"))) void AddNearSums(const float* x, const float* y,
                                                                             int count, float u, float v,
                                                                             const NearKernel& kernel,
                                                                             double sums[4]) {
  const float r2 = kernel.r2, f0 = kernel.f0, f1 = kernel.f1, f2 = kernel.f2;
  V8 a0 = {}, a1 = {}, a2 = {}, a3 = {};
  int k = 0;
  for (; k + 8 <= count; k += 8) {
    V8 dx, dy;
    DF3D_LOAD8(dx, x + k);
    DF3D_LOAD8(dy, y + k);
    dx -= u;
    dy -= v;
    const V8 d2 = dx * dx + dy * dy;
    const V8 q = 1.0f / (1.0f + d2);
    const V8 e = d2 - r2;
    const V8 w = d2 < r2 ? q * q - (f0 + e * (f1 + e * f2)) : V8{};
    a0 += w;
    a1 += w * dx;
    a2 += w * dy;
    a3 += w * d2;
  }
  double s0 = DF3D_TOTAL8(a0), s1 = DF3D_TOTAL8(a1), s2 = DF3D_TOTAL8(a2), s3 = DF3D_TOTAL8(a3);
  for (; k < count; ++k) {
    const float dx = x[k] - u, dy = y[k] - v;
    const float d2 = dx * dx + dy * dy;
    if (d2 >= r2) continue;
    const float q = 1.0f / (1.0f + d2), e = d2 - r2;
    const float w = q * q - (f0 + e * (f1 + e * f2));
    s0 += w;
    s1 += w * dx;
    s2 += w * dy;
    s3 += w * d2;
  }
  sums[0] += s0;
  sums[1] += s1;
  sums[2] += s2;
  sums[3] += s3;
}

__attribute__((target_clones("arch=x86-64-v3", "default"))) void AttractiveForce(
    const float* y, const int* col, const float* p, std::int64_t edges, float u, float v, double force[2]) {
  V8 ax = {}, ay = {};
  std::int64_t e = 0;
  for (; e + 8 <= edges; e += 8) {
    const float* y0 = y + 2 * static_cast<std::int64_t>(col[e]);
    const float* y1 = y + 2 * static_cast<std::int64_t>(col[e + 1]);
    const float* y2 = y + 2 * static_cast<std::int64_t>(col[e + 2]);
    const float* y3 = y + 2 * static_cast<std::int64_t>(col[e + 3]);
    const float* y4 = y + 2 * static_cast<std::int64_t>(col[e + 4]);
    const float* y5 = y + 2 * static_cast<std::int64_t>(col[e + 5]);
    const float* y6 = y + 2 * static_cast<std::int64_t>(col[e + 6]);
    const float* y7 = y + 2 * static_cast<std::int64_t>(col[e + 7]);
    V8 dx = {y0[0], y1[0], y2[0], y3[0], y4[0], y5[0], y6[0], y7[0]};
    V8 dy = {y0[1], y1[1], y2[1], y3[1], y4[1], y5[1], y6[1], y7[1]};
    dx = u - dx;
    dy = v - dy;
    V8 pe;
    DF3D_LOAD8(pe, p + e);
    const V8 w = pe / (1.0f + dx * dx + dy * dy);
    ax += w * dx;
    ay += w * dy;
  }
  double fx = DF3D_TOTAL8(ax), fy = DF3D_TOTAL8(ay);
  for (; e < edges; ++e) {
    const float* yj = y + 2 * static_cast<std::int64_t>(col[e]);
    const float dx = u - yj[0], dy = v - yj[1];
    const float w = p[e] / (1.0f + dx * dx + dy * dy);
    fx += w * dx;
    fy += w * dy;
  }
  force[0] = fx;
  force[1] = fy;
}

}  // namespace df3d
