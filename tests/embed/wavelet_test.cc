#include "df3d/embed/wavelet.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <vector>

#include "df3d/util/error.h"

namespace df3d {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kPi = std::numbers::pi;

// MotionMapper's fastWavelet_morlet_convolution_parallel.m step by step, with the fftshift-ed
// spectrum and O(N^2) DFTs in place of FFTs: an evaluation independent of FFTW and of the
// bin-order bookkeeping of the implementation.
Eigen::ArrayXXd ReferenceAmplitudes(const Eigen::ArrayXd& trace, double fps,
                                    const std::vector<double>& frequencies, double omega0) {
  const int n = static_cast<int>(trace.size());
  std::vector<double> x(trace.data(), trace.data() + n);
  if (n % 2 == 1) x.push_back(0);
  const int m = static_cast<int>(x.size());
  std::vector<double> padded(m / 2, 0.0);
  padded.insert(padded.end(), x.begin(), x.end());
  padded.insert(padded.end(), m / 2, 0.0);
  const int length = static_cast<int>(padded.size());
  const double dt = 1 / fps;

  std::vector<std::complex<double>> roots(length);  // exp(-2 pi i r / L)
  for (int r = 0; r < length; ++r) roots[r] = std::polar(1.0, -2 * kPi * r / length);
  std::vector<std::complex<double>> x_hat(length);  // fft(x)
  for (int k = 0; k < length; ++k) {
    for (int t = 0; t < length; ++t) x_hat[k] += padded[t] * roots[(static_cast<long>(k) * t) % length];
  }
  std::vector<std::complex<double>> shifted(length);  // fftshift(x_hat)
  for (int p = 0; p < length; ++p) shifted[p] = x_hat[(p + length / 2) % length];

  Eigen::ArrayXXd amplitudes(frequencies.size(), n);
  for (std::size_t i = 0; i < frequencies.size(); ++i) {
    const double s = (omega0 + std::sqrt(2 + omega0 * omega0)) / (4 * kPi * frequencies[i]);
    std::vector<std::complex<double>> product(length);
    for (int p = 0; p < length; ++p) {
      const double omega = 2 * kPi * (p - length / 2) / (length * dt);
      const double w = -omega * s;
      product[p] = std::pow(kPi, -0.25) * std::exp(-0.5 * (w - omega0) * (w - omega0)) * shifted[p];
    }
    for (int t = 0; t < n; ++t) {  // the samples idx = M/2 + 1 .. (1-based) of the original trace
      const int sample = m / 2 + t;
      std::complex<double> q = 0;  // ifft(product)(sample) * sqrt(s)
      for (int p = 0; p < length; ++p)
        q += product[p] * std::conj(roots[(static_cast<long>(p) * sample) % length]);
      q *= std::sqrt(s) / length;
      amplitudes(i, t) = std::abs(q) * std::pow(kPi, -0.25) *
                         std::exp(0.25 * std::pow(omega0 - std::sqrt(omega0 * omega0 + 2), 2)) /
                         std::sqrt(2 * s);
    }
  }
  return amplitudes;
}

Eigen::ArrayXd RandomTrace(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::ArrayXd trace(n);
  for (int t = 0; t < n; ++t) trace[t] = normal(rng);
  return trace;
}

Eigen::ArrayXd Sinusoid(int n, double fps, double hz) {
  return Eigen::ArrayXd::LinSpaced(n, 0, n - 1).unaryExpr([&](double t) {
    return std::sin(2 * kPi * hz * t / fps);
  });
}

class MorletAgainstDefinition : public ::testing::TestWithParam<int> {};

TEST_P(MorletAgainstDefinition, EqualsMotionMapperEvaluatedWithPlainDfts) {
  const int n = GetParam();
  const double fps = 100;
  const std::vector<double> frequencies = WaveletFrequencies({});
  ASSERT_EQ(frequencies.size(), 25u);
  const Eigen::ArrayXd trace = RandomTrace(n, 7);
  const Eigen::ArrayXXd expected = ReferenceAmplitudes(trace, fps, frequencies, 5.0);
  const Eigen::ArrayXXd actual = MorletAmplitudes(trace, fps, frequencies, 5.0);
  ASSERT_EQ(actual.rows(), 25);
  ASSERT_EQ(actual.cols(), n);
  for (int f = 0; f < 25; ++f) {
    const double scale = expected.row(f).maxCoeff();
    ASSERT_GT(scale, 0);
    EXPECT_LE((actual.row(f) - expected.row(f)).abs().maxCoeff() / scale, 1e-6) << frequencies[f] << " Hz";
  }
}

INSTANTIATE_TEST_SUITE_P(EvenAndOdd, MorletAgainstDefinition, ::testing::Values(200, 201));

TEST(Morlet, SinusoidPeaksAtItsFrequency) {
  const double fps = 100;
  const std::vector<double> frequencies = WaveletFrequencies({});
  const int n = 2000;
  for (const int index : {3, 12, 20}) {
    const Eigen::ArrayXXd amplitudes =
        MorletAmplitudes(Sinusoid(n, fps, frequencies[index]), fps, frequencies, 5);
    Eigen::Index peak = -1;
    amplitudes.col(n / 2).maxCoeff(&peak);
    EXPECT_EQ(peak, index) << frequencies[index] << " Hz";
  }
}

TEST(Morlet, UnitSinusoidHasTheSameAmplitudeAtEveryFrequency) {
  const double fps = 100;
  const int n = 2000;
  const double low = MorletAmplitudes(Sinusoid(n, fps, 5), fps, {5}, 5)(0, n / 2);
  const double high = MorletAmplitudes(Sinusoid(n, fps, 40), fps, {40}, 5)(0, n / 2);
  EXPECT_GT(low, 0.1);
  EXPECT_NEAR(high / low, 1.0, 0.03) << "5 Hz: " << low << ", 40 Hz: " << high;
}

TEST(Morlet, ScaleFormula) { EXPECT_NEAR(MorletScale(10, 5), (5 + std::sqrt(27.0)) / (40 * kPi), 1e-15); }

TEST(WaveletFrequencies, GeometricFromMinToMax) {
  const std::vector<double> f = WaveletFrequencies({});
  ASSERT_EQ(f.size(), 25u);
  EXPECT_EQ(f.front(), 5.0);
  EXPECT_EQ(f.back(), 50.0);
  const double ratio = std::pow(10.0, 1.0 / 24);
  for (std::size_t i = 1; i < f.size(); ++i) EXPECT_NEAR(f[i] / f[i - 1], ratio, 1e-12) << i;

  WaveletOptions single;
  single.num_frequencies = 1;
  single.min_hz = single.max_hz = 8;
  EXPECT_EQ(WaveletFrequencies(single), std::vector<double>{8.0});
}

TEST(WaveletFrequencies, RejectsBadOptions) {
  WaveletOptions options;
  options.min_hz = 0;
  EXPECT_THAT([&] { WaveletFrequencies(options); },
              ThrowsMessage<InputError>(HasSubstr("min_hz must be positive")));
  options.min_hz = 60;
  EXPECT_THAT([&] { WaveletFrequencies(options); }, ThrowsMessage<InputError>(HasSubstr("max_hz (50)")));
  options.min_hz = 5;
  options.num_frequencies = 1;
  EXPECT_THAT([&] { WaveletFrequencies(options); }, ThrowsMessage<InputError>(HasSubstr("at least 2")));
  options.min_hz = 50;
  options.num_frequencies = 3;
  EXPECT_THAT([&] { WaveletFrequencies(options); }, ThrowsMessage<InputError>(HasSubstr("must be 1")));
}

TEST(Morlet, RejectsBadInput) {
  const std::vector<double> frequencies = {5, 10};
  EXPECT_THAT([&] { MorletAmplitudes(Eigen::ArrayXd::Ones(1), 100, frequencies, 5); },
              ThrowsMessage<InputError>(HasSubstr("at least 2 samples, got 1")));
  EXPECT_THAT([&] { MorletAmplitudes(Eigen::ArrayXd::Ones(10), 0, frequencies, 5); },
              ThrowsMessage<InputError>(HasSubstr("fps must be positive")));
  EXPECT_THAT([&] { MorletAmplitudes(Eigen::ArrayXd::Ones(10), -25, frequencies, 5); },
              ThrowsMessage<InputError>(HasSubstr("fps must be positive")));
  EXPECT_THAT(
      [&] {
        MorletAmplitudes(Eigen::ArrayXd::Ones(10), 100, {5, 60}, 5);
      },
      ThrowsMessage<InputError>(HasSubstr("60 Hz is above the Nyquist frequency 50 Hz")));
  Eigen::ArrayXd nan_trace = Eigen::ArrayXd::Ones(10);
  nan_trace[4] = std::nan("");
  EXPECT_THAT([&] { MorletAmplitudes(nan_trace, 100, frequencies, 5); },
              ThrowsMessage<InputError>(HasSubstr("sample 4")));

  WaveletOptions options;
  options.max_hz = 60;
  EXPECT_THAT([&] { WaveletSpectra(Eigen::ArrayXXd::Ones(10, 2), 100, options); },
              ThrowsMessage<InputError>(HasSubstr("60 Hz is above the Nyquist frequency 50 Hz")));
  EXPECT_THAT([&] { WaveletSpectra(Eigen::ArrayXXd::Ones(1, 2), 100, {}); },
              ThrowsMessage<InputError>(HasSubstr("at least 2 samples")));
}

TEST(WaveletSpectra, LayoutNansAndThreads) {
  const int frames = 300;
  const double fps = 100;
  const WaveletOptions options;
  const std::vector<double> frequencies = WaveletFrequencies(options);
  Eigen::ArrayXXd traces(frames, 3);
  traces.col(0) = RandomTrace(frames, 1) + 40;  // an offset that the mean removal takes away
  traces.col(1) = RandomTrace(frames, 2);
  traces.col(2).setConstant(std::nan(""));
  const std::vector<int> gaps = {0, 1, 100, 101, 102, 299};
  for (const int t : gaps) traces(t, 1) = std::nan("");

  const Eigen::MatrixXf spectra = WaveletSpectra(traces, fps, options, 1);
  ASSERT_EQ(spectra.rows(), frames);
  ASSERT_EQ(spectra.cols(), 3 * 25);

  // Feature 0: its 25 frequencies, ascending, of the centred trace.
  const Eigen::ArrayXXd expected0 =
      MorletAmplitudes(traces.col(0) - traces.col(0).mean(), fps, frequencies, 5);
  for (int f = 0; f < 25; ++f) {
    const double scale = expected0.row(f).maxCoeff();
    EXPECT_LE((spectra.col(f).cast<double>().array() - expected0.row(f).transpose()).abs().maxCoeff() / scale,
              1e-4)
        << f;
  }

  // Feature 1: NaNs filled (nearest at the ends, linear inside) for the transform, zeroed after.
  Eigen::ArrayXd filled = traces.col(1);
  filled[0] = filled[1] = filled[2];
  filled[299] = filled[298];
  for (int t = 100; t <= 102; ++t) filled[t] = filled[99] + (t - 99) * (filled[103] - filled[99]) / 4;
  double sum = 0;
  for (int t = 0; t < frames; ++t) {
    if (!std::isnan(traces(t, 1))) sum += traces(t, 1);
  }
  filled -= sum / (frames - static_cast<double>(gaps.size()));
  const Eigen::ArrayXXd expected1 = MorletAmplitudes(filled, fps, frequencies, 5);
  for (int f = 0; f < 25; ++f) {
    const double scale = expected1.row(f).maxCoeff();
    for (int t = 0; t < frames; ++t) {
      const bool gap = std::isnan(traces(t, 1));
      const double expected = gap ? 0.0 : expected1(f, t);
      ASSERT_NEAR(spectra(t, 25 + f), expected, 1e-4 * scale) << "frequency " << f << ", frame " << t;
    }
  }

  // Feature 2, all NaN: all zeros.
  EXPECT_TRUE((spectra.middleCols(50, 25).array() == 0).all());

  const Eigen::MatrixXf threaded = WaveletSpectra(traces, fps, options, 2);
  EXPECT_TRUE((threaded.array() == spectra.array()).all());
}

TEST(WaveletSpectra, RejectsInfiniteSamples) {
  Eigen::ArrayXXd traces = Eigen::ArrayXXd::Ones(20, 2);
  traces(7, 1) = INFINITY;
  EXPECT_THAT([&] { WaveletSpectra(traces, 100, {}); },
              ThrowsMessage<InputError>(HasSubstr("feature 1 is infinite at frame 7")));
}

}  // namespace
}  // namespace df3d
