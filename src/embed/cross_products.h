// The matrix product behind KL neighbours: every query spectrum against every reference's
// log-spectrum, C = A B^T in single precision. A register-blocked kernel (3 queries x 4
// references at a time, 8 lanes) compiled for x86-64-v3 (AVX2 + FMA) and for the baseline, the
// better one picked when the program starts; about twice Eigen's SSE2 product on such machines.
// Private to the embed module.
#pragma once

#include "df3d/embed/affinities.h"

namespace df3d {

// out[q * b.rows() + r] = a.row(first + q) . b.row(r) for q < count and every r.
void CrossProducts(const Spectra& a, Eigen::Index first, Eigen::Index count, const Spectra& b, float* out);

}  // namespace df3d
