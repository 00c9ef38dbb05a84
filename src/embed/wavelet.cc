// The Morlet transform of MotionMapper's fastWavelet_morlet_convolution_parallel.m (Berman et al.
// 2014), computed with FFTW.
//
// MotionMapper makes a trace of n samples even (M = n, or n + 1 with a 0 appended), pads it with
// M/2 zeros on both sides (L = 2M samples), takes its FFT, fftshift-s it, multiplies it by the
// conjugate Morlet transform at -omega*s on the grid omega_j = 2 pi j / (L dt), j = -L/2..L/2-1,
// inverse-transforms, multiplies by sqrt(s) and keeps the samples of the original trace. Its
// inverse FFT is applied to the shifted spectrum, which multiplies the result by (-1)^t; only |q|
// is used, so here the spectrum stays in FFTW's order, bin k taking the window of its signed
// frequency j = k (k < L/2) or k - L (k >= L/2), the same grid as MATLAB's.
#include "df3d/embed/wavelet.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <numbers>
#include <type_traits>
#include <utility>
#include <vector>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "fftw_planner.h"

namespace df3d {
namespace {

constexpr double kPi = std::numbers::pi;

struct FftwDeleter {
  void operator()(void* p) const { fftw_free(p); }
};
template <typename T>
using FftwBuffer = std::unique_ptr<T[], FftwDeleter>;

// FFTW-aligned memory, so that plans made on one buffer can run on another.
template <typename T>
FftwBuffer<T> Allocate(std::size_t count) {
  auto* p = static_cast<T*>(fftw_malloc(sizeof(T) * count));
  if (p == nullptr) throw std::bad_alloc();
  return FftwBuffer<T>(p);
}

fftw_complex* AsFftw(std::complex<double>* p) { return reinterpret_cast<fftw_complex*>(p); }

struct PlanDeleter {
  void operator()(fftw_plan plan) const {
    std::lock_guard lock(FftwPlannerMutex());
    fftw_destroy_plan(plan);
  }
};
using Plan = std::unique_ptr<std::remove_pointer_t<fftw_plan>, PlanDeleter>;

// The checks that MorletAmplitudes and WaveletSpectra share.
void CheckTransformInputs(Eigen::Index samples, double fps, const std::vector<double>& frequencies,
                          double omega0) {
  if (!(fps > 0) || !std::isfinite(fps)) {
    ThrowInputError("wavelet transform: fps must be positive, got {}", fps);
  }
  if (!(omega0 > 0) || !std::isfinite(omega0)) {
    ThrowInputError("wavelet transform: omega0 must be positive, got {}", omega0);
  }
  if (samples < 2) ThrowInputError("wavelet transform needs a trace of at least 2 samples, got {}", samples);
  if (samples > std::numeric_limits<int>::max() / 2 - 1) {
    ThrowInputError("wavelet transform: a trace of {} samples is too long for FFTW", samples);
  }
  double highest = 0;
  for (const double f : frequencies) {
    if (!(f > 0) || !std::isfinite(f)) ThrowInputError("wavelet frequency {} Hz is not positive", f);
    highest = std::max(highest, f);
  }
  if (highest > fps / 2) {
    ThrowInputError("wavelet frequency {} Hz is above the Nyquist frequency {} Hz of {} fps", highest,
                    fps / 2, fps);
  }
}

// Beyond |z| = 40 the window exp(-z^2 / 2) underflows to exactly 0 (below exp(-745)).
constexpr double kWindowReach = 40;

// The plans and windows of the transform of traces of one length. Made once and then shared,
// read-only, by the threads; each thread brings its own Workspace.
class MorletTransform {
 public:
  struct Workspace {
    FftwBuffer<double> padded;                  // L real samples: the zero-padded trace
    FftwBuffer<std::complex<double>> spectrum;  // L bins of its FFT
    FftwBuffer<std::complex<double>> product;   // spectrum x window, inverse-transformed in place
    Eigen::ArrayXd amplitudes;                  // n: one frequency's result
  };

  // Windows are computed on `threads` threads.
  MorletTransform(Eigen::Index samples, double fps, const std::vector<double>& frequencies, double omega0,
                  int threads)
      : samples_(samples), even_(samples + samples % 2), length_(2 * even_) {
    Workspace work = MakeWorkspace();  // FFTW_ESTIMATE plans do not touch these arrays
    {
      std::lock_guard lock(FftwPlannerMutex());
      const int n = static_cast<int>(length_);
      forward_.reset(fftw_plan_dft_r2c_1d(n, work.padded.get(), AsFftw(work.spectrum.get()), FFTW_ESTIMATE));
      inverse_.reset(fftw_plan_dft_1d(n, AsFftw(work.product.get()), AsFftw(work.product.get()),
                                      FFTW_BACKWARD, FFTW_ESTIMATE));
    }
    DF3D_CHECK(forward_ != nullptr && inverse_ != nullptr);
    windows_.resize(frequencies.size());
    ParallelFor(frequencies.size(), threads,
                [&](std::size_t f) { windows_[f] = MakeWindow(frequencies[f], fps, omega0); });
  }

  Workspace MakeWorkspace() const {
    const auto n = static_cast<std::size_t>(length_);
    return {Allocate<double>(n), Allocate<std::complex<double>>(n), Allocate<std::complex<double>>(n),
            Eigen::ArrayXd(samples_)};
  }

  // Calls sink(f, amplitudes) for every frequency index f, `amplitudes` holding one value per
  // sample of `trace` (`samples` finite values).
  template <typename Sink>
  void Run(const double* trace, Workspace& work, Sink&& sink) const {
    double* padded = work.padded.get();
    std::complex<double>* spectrum = work.spectrum.get();
    std::complex<double>* product = work.product.get();
    const Eigen::Index offset = even_ / 2;
    std::fill(padded, padded + length_, 0.0);
    std::copy(trace, trace + samples_, padded + offset);
    fftw_execute_dft_r2c(forward_.get(), padded, AsFftw(spectrum));
    // r2c gives bins 0..L/2; the others follow from the spectrum of a real trace being Hermitian.
    for (Eigen::Index k = length_ / 2 + 1; k < length_; ++k) spectrum[k] = std::conj(spectrum[length_ - k]);

    for (std::size_t f = 0; f < windows_.size(); ++f) {
      const Window& window = windows_[f];
      // Signed frequencies [-L/2, 0) live in bins [L/2, L), [0, L/2) in bins [0, L/2).
      ApplyWindow(window, -length_ / 2, 0, length_, spectrum, product);
      ApplyWindow(window, 0, length_ / 2, 0, spectrum, product);
      fftw_execute_dft(inverse_.get(), AsFftw(product), AsFftw(product));
      // |q|, in two passes so that Eigen vectorises the square root.
      for (Eigen::Index t = 0; t < samples_; ++t) work.amplitudes[t] = std::norm(product[offset + t]);
      work.amplitudes = work.amplitudes.sqrt() * window.factor;
      sink(f, std::as_const(work.amplitudes));
    }
  }

 private:
  struct Window {
    Eigen::Index first = 0;      // the signed bin j of values[0]
    std::vector<double> values;  // the window where it is not 0
    double factor = 0;           // from |ifft| to the amplitude
  };

  Window MakeWindow(double frequency, double fps, double omega0) const {
    const double s = MorletScale(frequency, omega0);
    const double pi_quarter = std::pow(kPi, -0.25);
    // morletConjFT(-omega s, omega0) = pi^(-1/4) exp(-z^2 / 2), z = -omega s - omega0, at the signed
    // bins j, omega = 2 pi j / (L dt) = j * step; only where |z| < kWindowReach can it be non-zero.
    const double step = 2 * kPi * fps / static_cast<double>(length_);
    const double half = static_cast<double>(length_ / 2);
    const auto lo =
        static_cast<Eigen::Index>(std::clamp(std::floor((-kWindowReach - omega0) / (step * s)), -half, half));
    const auto hi = static_cast<Eigen::Index>(
        std::clamp(std::ceil((kWindowReach - omega0) / (step * s)), -half, half - 1));
    Window window;
    window.first = lo;
    for (Eigen::Index j = lo; j <= hi; ++j) {
      const double z = -(static_cast<double>(j) * step) * s - omega0;
      window.values.push_back(pi_quarter * std::exp(-0.5 * z * z));
    }
    // Trim the exact zeros at both ends.
    while (!window.values.empty() && window.values.back() == 0) window.values.pop_back();
    const auto nonzero =
        std::find_if(window.values.begin(), window.values.end(), [](double v) { return v != 0; });
    window.first += nonzero - window.values.begin();
    window.values.erase(window.values.begin(), nonzero);
    // ifft's 1/L, MotionMapper's sqrt(s), and its correction that makes a sinusoid's amplitude
    // independent of its frequency.
    window.factor = std::sqrt(s) / static_cast<double>(length_) * pi_quarter *
                    std::exp(0.25 * std::pow(omega0 - std::sqrt(omega0 * omega0 + 2), 2)) / std::sqrt(2 * s);
    return window;
  }

  // product[j + shift] = window(j) * spectrum[j + shift] for the signed frequencies j in [begin, end).
  static void ApplyWindow(const Window& window, Eigen::Index begin, Eigen::Index end, Eigen::Index shift,
                          const std::complex<double>* spectrum, std::complex<double>* product) {
    const auto size = static_cast<Eigen::Index>(window.values.size());
    const Eigen::Index lo = std::clamp(window.first, begin, end);
    const Eigen::Index hi = std::clamp(window.first + size, lo, end);
    std::fill(product + begin + shift, product + lo + shift, 0.0);
    const double* w = window.values.data() - window.first;
    for (Eigen::Index j = lo; j < hi; ++j) product[j + shift] = w[j] * spectrum[j + shift];
    std::fill(product + hi + shift, product + end + shift, 0.0);
  }

  Eigen::Index samples_;  // n
  Eigen::Index even_;     // M: n made even
  Eigen::Index length_;   // L = 2M, the padded length
  Plan forward_;          // r2c, out of place
  Plan inverse_;          // c2c backward, in place
  std::vector<Window> windows_;
};

// `column` with its mean removed and its NaNs filled by linear interpolation (the nearest value at
// the ends). False if every sample is NaN.
bool CentreAndFill(const Eigen::Ref<const Eigen::ArrayXd>& column, std::vector<double>& out) {
  const Eigen::Index n = column.size();
  double sum = 0;
  Eigen::Index valid = 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    if (std::isnan(column[t])) continue;
    sum += column[t];
    ++valid;
  }
  if (valid == 0) return false;
  const double mean = sum / static_cast<double>(valid);
  out.assign(n, 0.0);
  Eigen::Index previous = -1;  // the last valid sample seen
  for (Eigen::Index t = 0; t <= n; ++t) {
    if (t < n && std::isnan(column[t])) continue;
    // Fill the gap (previous, t).
    for (Eigen::Index g = previous + 1; g < t; ++g) {
      if (previous < 0) {
        out[g] = column[t] - mean;
      } else if (t == n) {
        out[g] = column[previous] - mean;
      } else {
        const double a = static_cast<double>(g - previous) / static_cast<double>(t - previous);
        out[g] = (1 - a) * column[previous] + a * column[t] - mean;
      }
    }
    if (t < n) out[t] = column[t] - mean;
    previous = t;
  }
  return true;
}

}  // namespace

std::vector<double> WaveletFrequencies(const WaveletOptions& options) {
  const double lo = options.min_hz, hi = options.max_hz;
  const int count = options.num_frequencies;
  if (!(lo > 0) || !std::isfinite(lo)) ThrowInputError("wavelet min_hz must be positive, got {}", lo);
  if (!(hi >= lo) || !std::isfinite(hi)) {
    ThrowInputError("wavelet max_hz ({}) must not be below min_hz ({})", hi, lo);
  }
  if (lo == hi && count != 1) {
    ThrowInputError("wavelet min_hz and max_hz are both {} Hz: num_frequencies must be 1, got {}", lo, count);
  }
  if (lo < hi && count < 2) {
    ThrowInputError("wavelet num_frequencies must be at least 2 for {}..{} Hz, got {}", lo, hi, count);
  }
  std::vector<double> frequencies(count);
  for (int i = 0; i < count; ++i) {
    frequencies[i] = count == 1 ? lo : lo * std::pow(hi / lo, static_cast<double>(i) / (count - 1));
  }
  frequencies.back() = hi;  // exactly, not up to rounding
  return frequencies;
}

double MorletScale(double frequency_hz, double omega0) {
  return (omega0 + std::sqrt(2 + omega0 * omega0)) / (4 * kPi * frequency_hz);
}

Eigen::ArrayXXd MorletAmplitudes(const Eigen::Ref<const Eigen::ArrayXd>& trace, double fps,
                                 const std::vector<double>& frequencies, double omega0) {
  CheckTransformInputs(trace.size(), fps, frequencies, omega0);
  for (Eigen::Index t = 0; t < trace.size(); ++t) {
    if (!std::isfinite(trace[t])) ThrowInputError("wavelet transform: trace sample {} is {}", t, trace[t]);
  }
  const Eigen::ArrayXd samples = trace;  // contiguous, whatever the stride of `trace`
  Eigen::ArrayXXd amplitudes(static_cast<Eigen::Index>(frequencies.size()), trace.size());
  const MorletTransform transform(trace.size(), fps, frequencies, omega0, 1);
  MorletTransform::Workspace work = transform.MakeWorkspace();
  transform.Run(samples.data(), work, [&](std::size_t f, const Eigen::ArrayXd& row) {
    amplitudes.row(static_cast<Eigen::Index>(f)) = row.transpose();
  });
  return amplitudes;
}

Eigen::MatrixXf WaveletSpectra(const Eigen::ArrayXXd& traces, double fps, const WaveletOptions& options,
                               int threads) {
  const std::vector<double> frequencies = WaveletFrequencies(options);
  CheckTransformInputs(traces.rows(), fps, frequencies, options.omega0);
  const Eigen::Index frames = traces.rows(), features = traces.cols();
  const auto count = static_cast<Eigen::Index>(frequencies.size());
  for (Eigen::Index c = 0; c < features; ++c) {
    for (Eigen::Index t = 0; t < frames; ++t) {
      if (std::isinf(traces(t, c))) {
        ThrowInputError("wavelet transform: feature {} is infinite at frame {}", c, t);
      }
    }
  }
  Eigen::MatrixXf spectra(frames, features * count);
  if (features == 0) return spectra;
  const MorletTransform transform(frames, fps, frequencies, options.omega0, threads);
  // One worker per thread, each with its own scratch memory for all of its features (fresh memory
  // is slow to fault in): worker w takes features w, w + workers, ...
  const auto workers = std::min<Eigen::Index>(ResolveThreads(threads), features);
  ParallelFor(static_cast<std::size_t>(workers), static_cast<int>(workers), [&](std::size_t worker) {
    MorletTransform::Workspace work = transform.MakeWorkspace();
    std::vector<double> filled;
    for (auto c = static_cast<Eigen::Index>(worker); c < features; c += workers) {
      // Columns c * count .. (c + 1) * count - 1, contiguous in the column-major result.
      float* out = spectra.data() + c * count * frames;
      if (!CentreAndFill(traces.col(c), filled)) {
        std::fill(out, out + count * frames, 0.0f);
        continue;
      }
      transform.Run(filled.data(), work, [&](std::size_t f, const Eigen::ArrayXd& row) {
        Eigen::Map<Eigen::ArrayXf>(out + static_cast<Eigen::Index>(f) * frames, frames) = row.cast<float>();
      });
      for (Eigen::Index t = 0; t < frames; ++t) {
        if (!std::isnan(traces(t, c))) continue;
        for (Eigen::Index f = 0; f < count; ++f) out[f * frames + t] = 0.0f;
      }
    }
  });
  return spectra;
}

}  // namespace df3d
