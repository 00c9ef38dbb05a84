// The 1-euro filter (Casiez, Roussel & Vogel, CHI 2012): a low-pass filter whose cutoff rises
// with the signal's speed, so that slow drift is smoothed and fast steps are not delayed.
#pragma once

#include <Eigen/Core>

namespace df3d {

struct OneEuroOptions {
  double min_cutoff = 5.0;  // Hz: the cutoff at rest (lower smooths more, lags more)
  double beta = 0.05;       // cutoff increase per unit/s of speed (higher lags less when fast)
  double d_cutoff = 10.0;   // Hz: cutoff of the speed estimate
};

// Filters `trace` (samples at `rate` Hz) in place. NaN samples stay NaN and restart the filter,
// so a gap never spreads into the samples after it. Throws InputError for a rate or option <= 0.
void OneEuroFilter(Eigen::Ref<Eigen::ArrayXd> trace, double rate, const OneEuroOptions& options);

// Fills interior runs of at most `max_gap` NaN samples by linear interpolation between the
// samples around them; longer runs, and runs at either end, stay NaN.
void FillGaps(Eigen::Ref<Eigen::ArrayXd> trace, int max_gap);

}  // namespace df3d
