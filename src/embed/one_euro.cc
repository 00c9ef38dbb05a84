// The 1-euro filter as Casiez, Roussel & Vogel (CHI 2012) give it in their pseudocode: an
// exponential smoother whose cutoff follows the low-passed derivative of the filtered signal.
#include "df3d/embed/one_euro.h"

#include <cmath>
#include <numbers>

#include "df3d/util/error.h"

namespace df3d {
namespace {

// Smoothing factor of a first-order low-pass at `cutoff` Hz sampled at `rate` Hz.
double Alpha(double rate, double cutoff) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff);
  return 1.0 / (1.0 + tau * rate);
}

}  // namespace

void OneEuroFilter(Eigen::Ref<Eigen::ArrayXd> trace, double rate, const OneEuroOptions& options) {
  // Written as !(x > 0) so that NaN options are refused too.
  if (!(rate > 0) || !std::isfinite(rate)) ThrowInputError("1-euro filter: rate {} Hz, expected > 0", rate);
  if (!(options.min_cutoff > 0) || !std::isfinite(options.min_cutoff)) {
    ThrowInputError("1-euro filter: min_cutoff {} Hz, expected > 0", options.min_cutoff);
  }
  if (!(options.d_cutoff > 0) || !std::isfinite(options.d_cutoff)) {
    ThrowInputError("1-euro filter: d_cutoff {} Hz, expected > 0", options.d_cutoff);
  }
  if (!(options.beta >= 0) || !std::isfinite(options.beta)) {
    ThrowInputError("1-euro filter: beta {}, expected >= 0", options.beta);
  }
  const double alpha_d = Alpha(rate, options.d_cutoff);
  bool first = true;
  double x_hat = 0.0, dx_hat = 0.0;
  for (Eigen::Index i = 0; i < trace.size(); ++i) {
    const double x = trace[i];
    if (std::isnan(x)) {
      // The next known sample starts afresh, so nothing before the gap leaks past it.
      first = true;
      continue;
    }
    if (first) {
      x_hat = x;
      dx_hat = 0.0;
      first = false;
      continue;
    }
    const double dx = (x - x_hat) * rate;
    dx_hat += alpha_d * (dx - dx_hat);
    const double cutoff = options.min_cutoff + options.beta * std::abs(dx_hat);
    x_hat += Alpha(rate, cutoff) * (x - x_hat);
    trace[i] = x_hat;
  }
}

void FillGaps(Eigen::Ref<Eigen::ArrayXd> trace, int max_gap) {
  if (max_gap < 0) ThrowInputError("gap filling: max_gap {} frames, expected >= 0", max_gap);
  const Eigen::Index n = trace.size();
  Eigen::Index last_known = -1;  // index of the latest known sample
  for (Eigen::Index i = 0; i < n; ++i) {
    if (std::isnan(trace[i])) continue;
    const Eigen::Index gap = i - last_known - 1;
    if (last_known >= 0 && gap > 0 && gap <= max_gap) {
      const double a = trace[last_known], b = trace[i];
      for (Eigen::Index k = 1; k <= gap; ++k) {
        const double t = static_cast<double>(k) / static_cast<double>(gap + 1);
        trace[last_known + k] = a + t * (b - a);
      }
    }
    last_known = i;
  }
}

}  // namespace df3d
