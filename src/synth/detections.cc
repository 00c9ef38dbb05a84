#include "df3d/synth/detections.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace df3d::synth {
namespace {

// Joint position in its leg (0 body_coxa .. 4 tarsus_tip), or -1 for non-leg joints: legs
// are the skeleton's limbs of five joints.
std::vector<int> LegPosition(const Skeleton& skeleton) {
  std::vector<int> position(skeleton.num_joints(), -1);
  for (const auto& limb : skeleton.limbs()) {
    if (limb.joints.size() != 5) continue;
    for (int k = 0; k < 5; ++k) position[limb.joints[k]] = k;
  }
  return position;
}

// Same joint on a neighbouring leg of the same side (RF <-> RM <-> RH), or -1.
int NeighbourLegJoint(const Skeleton& skeleton, int joint, std::mt19937_64& rng) {
  std::vector<int> legs;
  int own = -1;
  for (const auto& limb : skeleton.limbs()) {
    if (limb.joints.size() != 5) continue;
    if (limb.name.front() != skeleton.joint_name(joint).front()) continue;
    const auto it = std::find(limb.joints.begin(), limb.joints.end(), joint);
    if (it != limb.joints.end()) own = static_cast<int>(legs.size());
    legs.push_back(limb.joints[0]);
  }
  if (own < 0 || legs.size() < 2) return -1;
  const int k = joint - legs[own];
  int other = own + ((rng() & 1) ? 1 : -1);
  if (other < 0 || other >= static_cast<int>(legs.size())) other = own == 0 ? 1 : own - 1;
  return legs[other] + k;
}

struct Peak {
  Eigen::Vector2d xy;
  double value;
};

}  // namespace

std::vector<Detection2D> NoisyDetections(const Truth2D& truth, const Rig& rig, const Skeleton& skeleton,
                                         const NoisyOptions& options, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x401543u);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Detection2D> rows;
  for (int f = 0; f < truth.frames; ++f) {
    for (int c = 0; c < truth.cameras; ++c) {
      for (int j = 0; j < truth.joints; ++j) {
        const std::size_t i = truth.Index(f, c, j);
        if (!truth.visible[i] || uniform(rng) < options.missing_rate) continue;
        Eigen::Vector2d xy = truth.pixel[i];
        double score = 0.6 + 0.35 * uniform(rng);
        const double draw = uniform(rng);
        if (draw < options.swap_rate) {
          xy = truth.pixel[truth.Index(f, c, skeleton.mirror()[j])];
        } else if (draw < options.swap_rate + options.outlier_rate) {
          const double angle = 2.0 * M_PI * uniform(rng), distance = 40.0 + 110.0 * uniform(rng);
          xy += distance * Eigen::Vector2d(std::cos(angle), std::sin(angle));
          score = 0.2 + 0.4 * uniform(rng);
        } else {
          xy += options.noise_px * Eigen::Vector2d(normal(rng), normal(rng));
        }
        if (xy.x() < 0 || xy.y() < 0 || xy.x() > rig.image_width - 1 || xy.y() > rig.image_height - 1)
          continue;
        rows.push_back({f, rig.cameras[c].id, j, xy.x(), xy.y(), score});
      }
    }
  }
  return rows;
}

Candidates MakeCandidates(const Truth2D& truth, const Rig& rig, const Skeleton& skeleton,
                          const CandidateOptions& options, std::uint64_t seed) {
  const VisibilityMask sees = ComputeVisibility(rig, skeleton);
  const std::vector<int> leg_position = LegPosition(skeleton);
  const int k_max = options.peaks;
  Candidates out;
  out.shape = {static_cast<std::size_t>(truth.cameras), static_cast<std::size_t>(truth.frames),
               static_cast<std::size_t>(truth.joints), static_cast<std::size_t>(k_max), 3};
  out.values.assign(static_cast<std::size_t>(truth.cameras) * truth.frames * truth.joints * k_max * 3,
                    std::nanf(""));
  std::mt19937_64 rng(seed ^ 0xca9d1dau);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector2d size(rig.image_width - 1, rig.image_height - 1);

  for (int c = 0; c < truth.cameras; ++c) {
    for (int f = 0; f < truth.frames; ++f) {
      for (int j = 0; j < truth.joints; ++j) {
        if (!sees(c, j)) continue;
        const std::size_t i = truth.Index(f, c, j);
        const bool visible = truth.visible[i];
        std::vector<Peak> peaks;
        const double sigma = options.noise_px * (visible ? 1.0 : 4.0);
        const double top = visible ? 0.55 + 0.4 * uniform(rng) : 0.15 + 0.25 * uniform(rng);
        peaks.push_back({truth.pixel[i] + sigma * Eigen::Vector2d(normal(rng), normal(rng)), top});
        // Distractors: the mirror-image joint, the same joint of a neighbouring leg, and for
        // distal joints a smear half way up the segment.
        const auto add = [&](int joint, double low, double high) {
          if (joint < 0 || joint == j) return;
          const Eigen::Vector2d xy =
              truth.pixel[truth.Index(f, c, joint)] + Eigen::Vector2d(normal(rng), normal(rng));
          peaks.push_back({xy, top * (low + (high - low) * uniform(rng))});
        };
        add(skeleton.mirror()[j], 0.1, 0.5);
        add(NeighbourLegJoint(skeleton, j, rng), 0.1, 0.5);
        const int position = leg_position[j];
        if (position >= 3) {
          const Eigen::Vector2d smear = 0.5 * (truth.pixel[i] + truth.pixel[truth.Index(f, c, j - 1)]);
          peaks.push_back(
              {smear + Eigen::Vector2d(normal(rng), normal(rng)), top * (0.2 + 0.4 * uniform(rng))});
        }
        const double wrong = position >= 3   ? options.distal_wrong_rate
                             : position == 2 ? options.middle_wrong_rate
                                             : options.proximal_wrong_rate;
        if (peaks.size() > 1 && uniform(rng) < wrong) {
          // A distractor wins: the network's typical mistake.
          const std::size_t winner = 1 + rng() % (peaks.size() - 1);
          peaks[winner].value = std::min(1.0, top * (1.05 + 0.2 * uniform(rng)));
        }
        while (static_cast<int>(peaks.size()) < k_max) {
          const Eigen::Vector2d xy = truth.pixel[i] + 60.0 * Eigen::Vector2d(normal(rng), normal(rng));
          peaks.push_back({xy, 0.01 + 0.07 * uniform(rng)});
        }
        std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.value > b.value; });
        float* out_peaks =
            &out.values[((static_cast<std::size_t>(c) * truth.frames + f) * truth.joints + j) * k_max * 3];
        int written = 0;
        for (const Peak& peak : peaks) {
          if (written == k_max) break;
          const Eigen::Vector2d xy = peak.xy.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(size);
          bool close = false;  // peaks are local maxima at least 1 px apart
          for (int w = 0; w < written; ++w) {
            close |= (Eigen::Vector2d(out_peaks[3 * w], out_peaks[3 * w + 1]) - xy).norm() < 1.0;
          }
          if (close) continue;
          out_peaks[3 * written] = static_cast<float>(xy.x());
          out_peaks[3 * written + 1] = static_cast<float>(xy.y());
          out_peaks[3 * written + 2] = static_cast<float>(peak.value);
          ++written;
        }
      }
    }
  }
  return out;
}

std::vector<Detection2D> ArgmaxDetections(const Candidates& candidates, const Rig& rig) {
  const std::size_t cameras = candidates.shape[0], frames = candidates.shape[1], joints = candidates.shape[2],
                    k = candidates.shape[3];
  std::vector<Detection2D> rows;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t c = 0; c < cameras; ++c) {
      for (std::size_t j = 0; j < joints; ++j) {
        const float* peak = &candidates.values[((c * frames + f) * joints + j) * k * 3];
        if (std::isnan(peak[0])) continue;
        rows.push_back(
            {static_cast<int>(f), rig.cameras[c].id, static_cast<int>(j), peak[0], peak[1], peak[2]});
      }
    }
  }
  return rows;
}

}  // namespace df3d::synth
