// The innermost loops of t-SNE's gradient, written with GCC/Clang vector types so that they run
// four lanes at a time, and compiled twice (x86-64-v3, i.e. AVX2 + FMA, and the baseline) with
// the better one picked when the program starts. Private to the embed module.
#pragma once

#include <cstdint>

namespace df3d {

// The short-range correction of the squared Student-t kernel: K2(d) minus the grid's smooth
// kernel f0 + f1 e + f2 e^2 (e = d^2 - r2), for sources within r2 of (u, v).
struct NearKernel {
  double r2 = 0.0;
  double f0 = 0.0, f1 = 0.0, f2 = 0.0;
};

// Adds to acc[0..3] the sums over sources k in [0, count) at (x[k], y[k]), |.|^2 = r2s[k], of
// w, w x, w y, w |.|^2 with w the near kernel at distance |(u, v) - (x[k], y[k])|.
void AddNearSums(const double* x, const double* y, const double* r2s, int count, double u, double v,
                 const NearKernel& kernel, double acc[4]);

// The attractive force on point (u, v) from its neighbours: the sums over edges e of
// p[e] (u - Y[col[e]]) / (1 + |u - Y[col[e]]|^2), Y row-major n x 2.
void AttractiveForce(const double* y, const int* col, const double* p, std::int64_t edges, double u, double v,
                     double force[2]);

}  // namespace df3d
