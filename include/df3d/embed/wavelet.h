// Morlet continuous wavelet transform of joint-angle traces, as MotionMapper computes it
// (Berman et al. 2014): built in the frequency domain (FFTW), the trace zero-padded by half its
// length on both sides, amplitudes corrected so that a sinusoid's amplitude does not depend on
// its frequency.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace df3d {

struct WaveletOptions {
  double omega0 = 5.0;       // Morlet's dimensionless centre frequency
  int num_frequencies = 25;  // frequencies, geometrically spaced over [min_hz, max_hz]
  double min_hz = 5.0;       // lowest frequency
  double max_hz = 50.0;      // highest frequency (at most the Nyquist frequency)
};

// The frequencies of the transform, ascending, geometrically spaced from min_hz to max_hz (both
// exactly). Throws InputError if the options are not positive and ordered: min_hz < max_hz needs
// num_frequencies >= 2; a single frequency is asked for with min_hz == max_hz and num_frequencies = 1.
std::vector<double> WaveletFrequencies(const WaveletOptions& options);

// Scale of the Morlet wavelet whose peak response is at `frequency_hz`:
// s = (omega0 + sqrt(2 + omega0^2)) / (4 pi f).
double MorletScale(double frequency_hz, double omega0);

// Amplitudes |W(s_f, t)| of `trace` (n samples at `fps`), one row per frequency of `frequencies`,
// one column per sample. InputError for a trace of fewer than 2 samples or with a non-finite
// sample, fps or omega0 not positive, or a frequency not positive or above the Nyquist frequency
// fps / 2.
Eigen::ArrayXXd MorletAmplitudes(const Eigen::Ref<const Eigen::ArrayXd>& trace, double fps,
                                 const std::vector<double>& frequencies, double omega0);

// The wavelet spectra of many traces: `traces` is frames x features; the result is frames x
// (features * frequencies), feature-major (feature 0's frequencies first, ascending). Each
// feature has its mean removed first; NaN samples are filled by linear interpolation (or the
// nearest value at the ends) for the transform and their amplitudes set to 0. Rows are NOT
// normalised here. Features are transformed in parallel on `threads` threads (0 = all cores); the
// result does not depend on `threads`. InputError as MorletAmplitudes, and for an infinite sample.
Eigen::MatrixXf WaveletSpectra(const Eigen::ArrayXXd& traces, double fps, const WaveletOptions& options,
                               int threads = 0);

}  // namespace df3d
