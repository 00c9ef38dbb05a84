#include "vector_loops.h"

#include <cstring>

namespace df3d {
namespace {

using V4 = double __attribute__((vector_size(32)));

// Four doubles from memory (no helper function: passing a V4 by value would change the ABI
// between the two builds).
#define DF3D_LOAD4(dst, src) std::memcpy(&(dst), (src), sizeof(V4))
#define DF3D_TOTAL4(v) (((v)[0] + (v)[1]) + ((v)[2] + (v)[3]))

}  // namespace

__attribute__((target_clones("arch=x86-64-v3", "default"))) void AddNearSums(const double* x, const double* y,
                                                                             const double* r2s, int count,
                                                                             double u, double v,
                                                                             const NearKernel& kernel,
                                                                             double acc[4]) {
  const double r2 = kernel.r2, f0 = kernel.f0, f1 = kernel.f1, f2 = kernel.f2;
  V4 a0 = {}, a1 = {}, a2 = {}, a3 = {};
  int k = 0;
  for (; k + 4 <= count; k += 4) {
    V4 bx, by, br2;
    DF3D_LOAD4(bx, x + k);
    DF3D_LOAD4(by, y + k);
    DF3D_LOAD4(br2, r2s + k);
    const V4 dx = u - bx, dy = v - by;
    const V4 d2 = dx * dx + dy * dy;
    const V4 q = 1.0 / (1.0 + d2);
    const V4 e = d2 - r2;
    const V4 w = d2 < r2 ? q * q - (f0 + e * (f1 + e * f2)) : V4{};
    a0 += w;
    a1 += w * bx;
    a2 += w * by;
    a3 += w * br2;
  }
  double s0 = DF3D_TOTAL4(a0), s1 = DF3D_TOTAL4(a1), s2 = DF3D_TOTAL4(a2), s3 = DF3D_TOTAL4(a3);
  for (; k < count; ++k) {
    const double dx = u - x[k], dy = v - y[k];
    const double d2 = dx * dx + dy * dy;
    if (d2 >= r2) continue;
    const double q = 1.0 / (1.0 + d2), e = d2 - r2;
    const double w = q * q - (f0 + e * (f1 + e * f2));
    s0 += w;
    s1 += w * x[k];
    s2 += w * y[k];
    s3 += w * r2s[k];
  }
  acc[0] += s0;
  acc[1] += s1;
  acc[2] += s2;
  acc[3] += s3;
}

__attribute__((target_clones("arch=x86-64-v3", "default"))) void AttractiveForce(const double* y,
                                                                                 const int* col,
                                                                                 const double* p,
                                                                                 std::int64_t edges, double u,
                                                                                 double v, double force[2]) {
  V4 ax = {}, ay = {};
  std::int64_t e = 0;
  for (; e + 4 <= edges; e += 4) {
    const double* y0 = y + 2 * static_cast<std::int64_t>(col[e]);
    const double* y1 = y + 2 * static_cast<std::int64_t>(col[e + 1]);
    const double* y2 = y + 2 * static_cast<std::int64_t>(col[e + 2]);
    const double* y3 = y + 2 * static_cast<std::int64_t>(col[e + 3]);
    const V4 dx = u - V4{y0[0], y1[0], y2[0], y3[0]};
    const V4 dy = v - V4{y0[1], y1[1], y2[1], y3[1]};
    V4 pe;
    DF3D_LOAD4(pe, p + e);
    const V4 w = pe / (1.0 + dx * dx + dy * dy);
    ax += w * dx;
    ay += w * dy;
  }
  double fx = DF3D_TOTAL4(ax), fy = DF3D_TOTAL4(ay);
  for (; e < edges; ++e) {
    const double* yj = y + 2 * static_cast<std::int64_t>(col[e]);
    const double dx = u - yj[0], dy = v - yj[1];
    const double w = p[e] / (1.0 + dx * dx + dy * dy);
    fx += w * dx;
    fy += w * dy;
  }
  force[0] = fx;
  force[1] = fy;
}

}  // namespace df3d
