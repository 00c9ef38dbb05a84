// The 1-euro filter (Casiez, Roussel & Vogel, CHI 2012): a low-pass filter whose cutoff rises
// with the signal's speed, so that slow drift is smoothed and fast steps are not delayed.
#pragma once

#include <Eigen/Core>

namespace df3d {

// Defaults for 3D keypoint traces (Points3D's "millimetres": a DeepFly3D calibration makes a fly
// about 1.5 times its size) at about 100 fps, tuned on the synthetic fly (df3d::synth) walking
// forward at 8, 10 and 12 steps/s, 400 frames at 100 fps, with Gaussian noise of 0.01 on every
// coordinate, for the least RMS error of ComputeJointAngles' 34 angles against the noise-free
// ones. Measured (degrees RMS): unfiltered 2.15; these defaults 1.89 at 10 steps/s, 1.84 at 8,
// 1.62 grooming, 1.61 at rest; the former 5 Hz / 0.05 / 10 Hz 5.7 walking (all lag), 0.87 at
// rest. The minimum is flat in min_cutoff (0.3-5 Hz alike) and in d_cutoff from 100 Hz: beta
// must be large because a 40 ms swing is fast and a short coxa turns quickly while its end
// moves little. Half the remaining error is lag: on noise-free traces the filter costs 0.87 at
// 10 steps/s (1.5-1.8 on ThC_yaw), so on traces much cleaner than 0.01 it loses on walking
// (noise 0.003: 0.65 unfiltered, 0.98 filtered).
struct OneEuroOptions {
  double min_cutoff = 1.0;  // Hz: the cutoff at rest (lower smooths more, lags more)
  double beta = 20.0;       // Hz per unit/s of speed: cutoff increase (higher lags less when fast)
  double d_cutoff = 100.0;  // Hz: cutoff of the speed estimate (above Nyquist: barely smoothed)
};

// Filters `trace` (samples at `rate` Hz) in place, as the paper's pseudocode: alpha(cutoff) =
// 1 / (1 + tau * rate) with tau = 1 / (2 pi cutoff); the speed is that of the filtered signal,
// (x_i - x^_(i-1)) * rate, low-passed at d_cutoff; cutoff = min_cutoff + beta * |speed|; the
// first sample passes through with speed 0. NaN samples stay NaN and restart the filter, so a
// gap never spreads into the samples after it. Throws InputError for a rate, min_cutoff or
// d_cutoff <= 0 or a beta < 0 (beta 0 is a plain low-pass).
void OneEuroFilter(Eigen::Ref<Eigen::ArrayXd> trace, double rate, const OneEuroOptions& options);

// Fills interior runs of at most `max_gap` NaN samples by linear interpolation between the
// samples around them; longer runs, and runs at either end, stay NaN. Throws InputError for a
// max_gap < 0.
void FillGaps(Eigen::Ref<Eigen::ArrayXd> trace, int max_gap);

}  // namespace df3d
