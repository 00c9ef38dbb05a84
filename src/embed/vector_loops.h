// The innermost loops of t-SNE's gradient, in single precision with GCC/Clang vector types so
// that they run eight lanes at a time, compiled twice (x86-64-v3, i.e. AVX2 + FMA, and the
// baseline) with the better one picked when the program starts. Both work on offsets from the
// point at hand, small numbers that single precision holds well; totals are double.
// Private to the embed module.
#pragma once

#include <cstdint>

namespace df3d {

// The short-range correction of the squared Student-t kernel: K2(d) minus the grid's smooth
// kernel f0 + f1 e + f2 e^2 (e = d^2 - r2), for sources within r2 of the point.
struct NearKernel {
  float r2 = 0.0f;
  float f0 = 0.0f, f1 = 0.0f, f2 = 0.0f;
};

// Over sources k in [0, count) at (x[k], y[k]) and with d = (x[k] - u, y[k] - v): adds the sums
// of w, w d_x, w d_y and w |d|^2 to sums[0..3], w the near kernel at |d|.
void AddNearSums(const float* x, const float* y, int count, float u, float v, const NearKernel& kernel,
                 double sums[4]);

// The attractive force on a point at (u, v) from its neighbours: the sums over edges e of
// p[e] (u - Y[col[e]]) / (1 + |u - Y[col[e]]|^2), Y row-major n x 2.
void AttractiveForce(const float* y, const int* col, const float* p, std::int64_t edges, float u, float v,
                     double force[2]);

}  // namespace df3d
