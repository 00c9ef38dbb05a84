#include "df3d/synth/defocus.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>

namespace df3d::synth {
namespace {

constexpr int kSteps = 4;  // blur levels from in focus to the most defocus; between two, blended
// Blurs at least this wide are computed at half resolution: what they leave is too smooth to
// tell the difference.
constexpr double kHalfResolutionSigma = 3.0;
constexpr int kTile = 64;  // px: the region is blurred by tiles, each at the levels it needs

double Step(const Lens& lens) { return lens.max_sigma / kSteps; }

double LevelSigma(const Lens& lens, int k) {
  const double defocus = Step(lens) * k;
  return std::sqrt(lens.base_sigma * lens.base_sigma + defocus * defocus);
}

// A pixel of that defocus takes (1 - weight) of level `lower`'s blur and weight of the next's.
struct Blend {
  int lower;
  float weight;
};
Blend BlendAt(float defocus, float step) {
  const float position = defocus / step;
  if (position >= static_cast<float>(kSteps)) return {kSteps, 0.0f};
  const int lower = static_cast<int>(position);
  return {lower, position - static_cast<float>(lower)};
}

// o[x] for x < n: the blend of levels[k][x] and levels[k + 1][x] that defocus s[x] takes. In
// SIMD lanes (each lane picks its levels by selects, so that a level a lane does not use, which
// may hold anything there, never enters its sum), the same arithmetic as BlendAt's in the tail.
void BlendLevels(const float* s, const float* const* levels, int n, float step, float* o) {
  using namespace cv;
  int x = 0;
#if CV_SIMD
  const v_float32 steps = vx_setall_f32(step), most = vx_setall_f32(static_cast<float>(kSteps)),
                  zero = vx_setzero_f32();
  for (; x + v_float32::nlanes <= n; x += v_float32::nlanes) {
    const v_float32 position = vx_load(s + x) / steps;
    const v_float32 beyond = position >= most;
    const v_int32 lower = v_trunc(position);
    const v_float32 weight = v_select(beyond, zero, position - v_cvt_f32(lower));
    v_float32 value = vx_load(levels[kSteps] + x), next = value;
    for (int k = kSteps - 1; k >= 0; --k) {
      const v_float32 at_k = v_reinterpret_as_f32(lower == vx_setall_s32(k)) & ~beyond;
      value = v_select(at_k, vx_load(levels[k] + x), value);
      next = v_select(at_k, vx_load(levels[k + 1] + x), next);
    }
    v_store(o + x, v_select(weight > zero, value + weight * (next - value), value));
  }
#endif
  for (; x < n; ++x) {
    const auto [k, w] = BlendAt(s[x], step);
    const float value = levels[k][x];
    o[x] = w > 0.0f ? value + w * (levels[k + 1][x] - value) : value;
  }
}

// Depths beyond this are +inf: nothing is there.
constexpr float kNothing = std::numeric_limits<float>::max();

// o[x] for x < n: the defocus (signed, px) of depth d[x], 0 where nothing is there. In SIMD
// lanes, the same arithmetic as the tail's (the same results for any depth but NaN, which the
// renderer never writes), here and in SpreadDefocus and Range.
void OwnDefocus(const float* d, int n, float scale, float offset, float limit, float* o) {
  using namespace cv;
  int x = 0;
#if CV_SIMD
  const v_float32 scales = vx_setall_f32(scale), offsets = vx_setall_f32(offset), low = vx_setall_f32(-limit),
                  high = vx_setall_f32(limit), nothing = vx_setall_f32(kNothing);
  for (; x + v_float32::nlanes <= n; x += v_float32::nlanes) {
    const v_float32 z = vx_load(d + x);
    const v_float32 own = v_min(v_max(z * scales + offsets, low), high);
    v_store(o + x, v_select(z > nothing, vx_setzero_f32(), own));
  }
#endif
  for (; x < n; ++x) o[x] = d[x] > kNothing ? 0.0f : std::clamp(d[x] * scale + offset, -limit, limit);
}

// s[x] for x < n: the largest of |o[x]| and the defocus its 2 x 2 block h = (x + odd) / 2
// spreads over it, front[h], and, where nothing is there (d[x] +inf), back[h].
void SpreadDefocus(const float* o, const float* d, const float* front, const float* back, bool odd, int n,
                   float* s) {
  using namespace cv;
  const auto one = [&](int x, int h) {
    s[x] = std::max({std::abs(o[x]), front[h], d[x] > kNothing ? back[h] : 0.0f});
  };
  int x = 0;
  if (odd && n > 0) {
    // Pixel 0 alone in its block; then pixels x and x + 1 share block (x - 1) / 2 of front + 1.
    one(0, 0);
    x = 1, ++front, ++back;
  }
#if CV_SIMD
  constexpr int kLanes = v_float32::nlanes;
  const v_float32 nothing = vx_setall_f32(kNothing), zero = vx_setzero_f32();
  for (; x + 2 * kLanes <= n; x += 2 * kLanes) {
    const int h = (x - (odd ? 1 : 0)) / 2;
    v_float32 front_pair[2], back_pair[2];  // each block's value twice over, for its two pixels
    v_zip(vx_load(front + h), vx_load(front + h), front_pair[0], front_pair[1]);
    v_zip(vx_load(back + h), vx_load(back + h), back_pair[0], back_pair[1]);
    for (int i = 0; i < 2; ++i) {
      const int at = x + i * kLanes;
      const v_float32 behind = v_select(vx_load(d + at) > nothing, back_pair[i], zero);
      v_store(s + at, v_max(v_max(v_abs(vx_load(o + at)), front_pair[i]), behind));
    }
  }
#endif
  for (; x < n; ++x) one(x, (x - (odd ? 1 : 0)) / 2);
}

// The least and most of v[0, n), n > 0.
std::pair<float, float> Range(const float* v, int n) {
  using namespace cv;
  float least = v[0], most = v[0];
  int x = 0;
#if CV_SIMD
  if (n >= v_float32::nlanes) {
    v_float32 lows = vx_load(v), highs = lows;
    for (x = v_float32::nlanes; x + v_float32::nlanes <= n; x += v_float32::nlanes) {
      const v_float32 values = vx_load(v + x);
      lows = v_min(lows, values), highs = v_max(highs, values);
    }
    least = v_reduce_min(lows), most = v_reduce_max(highs);
  }
#endif
  for (; x < n; ++x) least = std::min(least, v[x]), most = std::max(most, v[x]);
  return {least, most};
}

// How far a Gaussian blur of that sigma reaches, both as the kernels here gather and as a
// defocused pixel spreads over its neighbours (3 sigma: beyond, the tail adds under 0.5 %).
int Reach(double sigma) { return static_cast<int>(std::ceil(3.0 * sigma)); }

cv::Mat Resized(cv::Mat& buffer, const cv::Rect& box, int type) {
  if (buffer.cols < box.br().x || buffer.rows < box.br().y || buffer.type() != type)
    buffer.create(std::max(buffer.rows, box.br().y), std::max(buffer.cols, box.br().x), type);
  return buffer(box);
}

// `box` of `shade` blurred, into `out` (the box's size). The blur reads `shade` beyond the box.
void BlurBox(const cv::Mat& shade, const cv::Rect& box, double sigma, DefocusBuffers& b, cv::Mat out) {
  if (sigma <= 0.0) {
    shade(box).copyTo(out);
    return;
  }
  const int reach = Reach(sigma);
  if (sigma < kHalfResolutionSigma) {
    cv::GaussianBlur(shade(box), out, cv::Size(2 * reach + 1, 2 * reach + 1), sigma);
    return;
  }
  // At half resolution, on the image's even pixels (so that the background, blurred once, and
  // the same pixels blurred again under the fly agree), over the box and as far as the blur reads.
  const int x0 = std::max(0, box.x - reach) & ~1, y0 = std::max(0, box.y - reach) & ~1;
  const int x1 = std::min(shade.cols, (box.br().x + reach + 1) & ~1);
  const int y1 = std::min(shade.rows, (box.br().y + reach + 1) & ~1);
  const cv::Rect grown(x0, y0, x1 - x0, y1 - y0);
  cv::Mat half = Resized(b.half, cv::Rect(0, 0, grown.width / 2, grown.height / 2), CV_32FC1);
  cv::Mat up = Resized(b.up, cv::Rect(cv::Point(0, 0), grown.size()), CV_32FC1);
  cv::resize(shade(grown), half, half.size(), 0, 0, cv::INTER_AREA);
  // The halving and the interpolation back blur by about 1 px themselves.
  const double half_sigma = std::sqrt(sigma * sigma - 1.0) / 2.0;
  const int half_reach = Reach(half_sigma);
  // (Isolated: the buffer beyond the view holds what an earlier call left.)
  cv::GaussianBlur(half, half, cv::Size(2 * half_reach + 1, 2 * half_reach + 1), half_sigma, 0.0,
                   cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::resize(half, up, up.size(), 0, 0, cv::INTER_LINEAR);
  up(box - grown.tl()).copyTo(out);
}

}  // namespace

int DefocusReach(const Lens& lens) { return Reach(LevelSigma(lens, kSteps)) + Reach(lens.max_sigma) + 2; }

void BlurOutOfFocus(const cv::Mat& shade, const cv::Mat& depth, const Lens& lens, const cv::Rect& region,
                    DefocusBuffers& b, cv::Mat& out) {
  const cv::Rect image(0, 0, shade.cols, shade.rows);
  const cv::Rect inner = region & image;
  if (inner.empty()) return;
  if (lens.sigma_per_unit <= 0.0 || lens.max_sigma <= 0.0) {
    BlurBox(shade, inner, lens.base_sigma, b, out(inner));
    return;
  }
  // Each pixel's own defocus (signed: in front of the plane, negative), over the region and as
  // far around it as the blur of its neighbours spreads into it. (The buffers are views of
  // images that only grow, so that a render allocates nothing.)
  const int margin = Reach(lens.max_sigma) + 2;
  const int x0 = std::max(0, inner.x - margin) & ~1, y0 = std::max(0, inner.y - margin) & ~1;
  const cv::Rect around = cv::Rect(x0, y0, inner.br().x + margin - x0, inner.br().y + margin - y0) & image;
  const cv::Rect local(0, 0, around.width, around.height);
  const cv::Mat z = depth(around);
  cv::Mat own = Resized(b.own, local, CV_32FC1);
  const float scale = static_cast<float>(lens.sigma_per_unit);
  const float offset = static_cast<float>(-lens.sigma_per_unit * lens.focus);
  const float limit = static_cast<float>(lens.max_sigma);
  for (int y = 0; y < around.height; ++y)
    OwnDefocus(z.ptr<float>(y), around.width, scale, offset, limit, own.ptr<float>(y));
  // The levels each 2 x 2 block's most defocus in front of and behind the plane reaches, at half
  // resolution (the image's even pixels).
  const cv::Rect half_local(0, 0, (around.width + 1) / 2, (around.height + 1) / 2);
  cv::Mat reached[2] = {Resized(b.front, half_local, CV_8UC1), Resized(b.back, half_local, CV_8UC1)};
  cv::Mat halo[2] = {Resized(b.front_halo, half_local, CV_8UC1), Resized(b.back_halo, half_local, CV_8UC1)};
  cv::Mat mask = Resized(b.mask, half_local, CV_8UC1), dilated = Resized(b.dilated, half_local, CV_8UC1);
  float level_sigma[kSteps + 1], least_of_level[kSteps + 1];  // a level's defocus; the least that reaches it
  for (int k = 0; k <= kSteps; ++k) {
    level_sigma[k] = static_cast<float>(Step(lens) * k);
    least_of_level[k] = static_cast<float>(Step(lens) * k - 1e-6);
  }
  const auto level_of = [&](float defocus) {
    std::uint8_t k = 0;
    while (k < kSteps && defocus >= least_of_level[k + 1]) ++k;
    return k;
  };
  int highest_level[2] = {0, 0};
  for (int y = 0; y < half_local.height; ++y) {
    const float* rows[2] = {own.ptr<float>(2 * y), own.ptr<float>(std::min(2 * y + 1, around.height - 1))};
    std::uint8_t *f = reached[0].ptr<std::uint8_t>(y), *k = reached[1].ptr<std::uint8_t>(y);
    for (int x = 0; x < half_local.width; ++x) {
      const int x1 = std::min(2 * x + 1, around.width - 1);
      float lowest = 0.0f, highest = 0.0f;
      for (const float* row : rows)
        lowest = std::min({lowest, row[2 * x], row[x1]}), highest = std::max({highest, row[2 * x], row[x1]});
      f[x] = level_of(-lowest), k[x] = level_of(highest);
      highest_level[0] = std::max<int>(highest_level[0], f[x]);
      highest_level[1] = std::max<int>(highest_level[1], k[x]);
    }
  }
  // By levels: the blocks of at least level k spread it as far as the next level's blur reaches
  // (those in front of the focal plane over anything, those behind over empty pixels only,
  // below). The last two levels reach as far: they are spread together, each block its own.
  static_assert(kSteps >= 2);
  for (const int side : {0, 1}) {
    halo[side].setTo(0);
    for (int k = 1; k < kSteps && k <= highest_level[side]; ++k) {
      const int radius = (Reach(Step(lens) * std::min(k + 1, kSteps)) + 1) / 2 + 1;
      const cv::Mat kernel =
          cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * radius + 1, 2 * radius + 1));
      if (k == kSteps - 1)
        cv::threshold(reached[side], mask, k - 1, 0, cv::THRESH_TOZERO);  // level k or more: its own
      else
        cv::threshold(reached[side], mask, k - 1, k, cv::THRESH_BINARY);  // level k or more: k
      // (Isolated: the buffer beyond the view holds what an earlier call left.)
      cv::dilate(mask, dilated, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT | cv::BORDER_ISOLATED,
                 cv::Scalar(0));
      cv::max(halo[side], dilated, halo[side]);
    }
  }
  // The defocus each region pixel is blurred by: its own, or the most that spreads over it; and
  // the levels each tile of the region needs. The region is blurred by tiles, each at those
  // levels only; a row's consecutive tiles that need a level are blurred at it together.
  const cv::Rect at(inner.x - around.x, inner.y - around.y, inner.width, inner.height);
  cv::Mat defocus = Resized(b.spread, cv::Rect(0, 0, inner.width, inner.height), CV_32FC1);
  const float step = static_cast<float>(Step(lens));
  const int columns = (inner.width + kTile - 1) / kTile, rows = (inner.height + kTile - 1) / kTile;
  // (The levels grow with the defocus: a tile's lowest is its least defocus's, its highest its
  // most's.)
  b.tile_defocus.assign(static_cast<std::size_t>(columns) * rows,
                        {std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest()});
  // (Per row, the defocus each of its blocks spreads, in front and behind: at.x / 2 onwards.)
  const int blocks = (at.x + inner.width + 1) / 2 - at.x / 2;
  b.block_front.resize(blocks), b.block_back.resize(blocks);
  for (int y = 0; y < inner.height; ++y) {
    const int ly = at.y + y;
    const std::uint8_t *f = halo[0].ptr<std::uint8_t>(ly / 2), *k = halo[1].ptr<std::uint8_t>(ly / 2);
    for (int h = 0; h < blocks; ++h) {
      b.block_front[h] = level_sigma[f[at.x / 2 + h]];
      b.block_back[h] = level_sigma[k[at.x / 2 + h]];
    }
    float* s = defocus.ptr<float>(y);
    SpreadDefocus(own.ptr<float>(ly) + at.x, z.ptr<float>(ly) + at.x, b.block_front.data(),
                  b.block_back.data(), at.x % 2 == 1, inner.width, s);
    std::pair<float, float>* tiles = &b.tile_defocus[static_cast<std::size_t>(y / kTile) * columns];
    for (int column = 0; column < columns; ++column) {
      const auto [least, most] =
          Range(s + column * kTile, std::min(inner.width, (column + 1) * kTile) - column * kTile);
      tiles[column] = {std::min(tiles[column].first, least), std::max(tiles[column].second, most)};
    }
  }
  b.tile_levels.resize(b.tile_defocus.size());
  for (std::size_t i = 0; i < b.tile_defocus.size(); ++i) {
    const Blend most = BlendAt(b.tile_defocus[i].second, step);
    b.tile_levels[i] = {BlendAt(b.tile_defocus[i].first, step).lower,
                        most.weight > 0.0f ? most.lower + 1 : most.lower};
  }
  // Each pixel blended from the blurs of the two levels about its defocus.
  b.levels.resize(kSteps + 1);
  for (int k = 0; k <= kSteps; ++k) {
    Resized(b.levels[k], cv::Rect(0, 0, inner.width, inner.height), CV_32FC1);
    for (int row = 0; row < rows; ++row) {
      for (int first = 0; first < columns;) {
        const auto needs = [&](int column) {
          const std::pair<int, int>& tile = b.tile_levels[static_cast<std::size_t>(row) * columns + column];
          return tile.first <= k && k <= tile.second;
        };
        if (!needs(first)) {
          ++first;
          continue;
        }
        int end = first + 1;
        while (end < columns && needs(end)) ++end;
        const cv::Rect box = cv::Rect(first * kTile, row * kTile, (end - first) * kTile, kTile) &
                             cv::Rect(0, 0, inner.width, inner.height);
        BlurBox(shade, box + inner.tl(), LevelSigma(lens, k), b, b.levels[k](box));
        first = end;
      }
    }
  }
  for (int y = 0; y < inner.height; ++y) {
    const float* levels[kSteps + 1];
    for (int k = 0; k <= kSteps; ++k) levels[k] = b.levels[k].ptr<float>(y);
    BlendLevels(defocus.ptr<float>(y), levels, inner.width, step, out.ptr<float>(inner.y + y) + inner.x);
  }
}

}  // namespace df3d::synth
