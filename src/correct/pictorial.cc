#include "df3d/correct/pictorial.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace df3d {
namespace {

// Hypotheses of one joint in one frame.
struct JointHypotheses {
  std::vector<int> cameras;  // that see the joint and have candidates
  std::vector<Eigen::Vector3d> points;
  std::vector<double> unary;
};

}  // namespace

PictorialStructures::PictorialStructures(const CameraGroup& cameras, const VisibilityMask& visible,
                                         const Skeleton& skeleton, std::vector<BonePrior> priors,
                                         const PictorialOptions& options)
    : cameras_(cameras),
      visible_(visible),
      skeleton_(&skeleton),
      priors_(std::move(priors)),
      options_(options),
      triangulator_(cameras, {.refine_iterations = 0, .weight_by_score = false}),
      refiner_(cameras, {.refine_iterations = 3}) {
  for (const Camera& camera : cameras_.cameras) {
    rotation_.push_back(camera.RotationMatrix());
    distorted_.push_back(
        std::any_of(camera.distortion.begin(), camera.distortion.end(), [](double k) { return k != 0.0; }));
  }
  neighbours_.resize(skeleton.num_joints());
  for (const auto& [a, b] : skeleton.bones()) {
    const BonePrior* prior = nullptr;
    for (const BonePrior& p : priors_) {
      if ((p.parent == a && p.child == b) || (p.parent == b && p.child == a)) prior = &p;
    }
    neighbours_[a].push_back({b, prior});
    neighbours_[b].push_back({a, prior});
  }
}

CorrectedFrame PictorialStructures::Solve(const CandidateArray& candidates, int frame) const {
  const int joints = skeleton_->num_joints();
  const int num_cameras = static_cast<int>(cameras_.cameras.size());
  const double two_sigma2 = 2.0 * options_.sigma_px * options_.sigma_px;
  const double reach2 = 9.0 * options_.sigma_px * options_.sigma_px;

  auto project = [&](int c, const Eigen::Vector3d& x) -> Eigen::Vector2d {
    const Camera& camera = cameras_.cameras[c];
    const Eigen::Vector3d p = rotation_[c] * x + camera.translation;
    Eigen::Vector2d n(p.x() / p.z(), p.y() / p.z());
    if (distorted_[c]) n = camera.DistortNormalized(n);
    return {camera.intrinsics[0] * n.x() + camera.intrinsics[2],
            camera.intrinsics[1] * n.y() + camera.intrinsics[3]};
  };
  // This frame's candidate counts and log values, per (camera, joint).
  std::vector<int> count(static_cast<std::size_t>(num_cameras) * joints);
  std::vector<double> log_value(count.size() * candidates.peaks());
  for (int c = 0; c < num_cameras; ++c) {
    for (int j = 0; j < joints; ++j) {
      const std::size_t slot = static_cast<std::size_t>(c) * joints + j;
      count[slot] = visible_(c, j) ? candidates.Count(c, frame, j) : 0;
      const float* peaks = candidates.Peaks(c, frame, j);
      for (int i = 0; i < count[slot]; ++i) {
        log_value[slot * candidates.peaks() + i] = std::log(std::max(peaks[3 * i + 2], 1e-6f));
      }
    }
  }
  auto count_of = [&](int c, int j) { return count[static_cast<std::size_t>(c) * joints + j]; };
  // Undistorted normalised coordinates of the candidates that form hypotheses, once per frame.
  const int pairs_k = options_.pair_candidates;
  std::vector<Eigen::Vector2d> normalized(count.size() * pairs_k);
  for (int c = 0; c < num_cameras; ++c) {
    for (int j = 0; j < joints; ++j) {
      const std::size_t slot = static_cast<std::size_t>(c) * joints + j;
      const float* peaks = candidates.Peaks(c, frame, j);
      for (int i = 0; i < std::min(pairs_k, count[slot]); ++i) {
        normalized[slot * pairs_k + i] = triangulator_.Normalize({c, {peaks[3 * i], peaks[3 * i + 1]}, 1.0});
      }
    }
  }
  // log heatmap likelihood of camera c at pixel q, from its best candidate: log(value) - d^2/2s^2.
  const double log_floor = std::log(options_.floor);
  auto likelihood = [&](int c, int j, const Eigen::Vector2d& q) {
    const std::size_t slot = static_cast<std::size_t>(c) * joints + j;
    const float* peaks = candidates.Peaks(c, frame, j);
    double best = log_floor;
    for (int i = 0; i < count[slot]; ++i) {
      const double dx = q.x() - peaks[3 * i], dy = q.y() - peaks[3 * i + 1];
      const double d2 = dx * dx + dy * dy;
      if (d2 < reach2) best = std::max(best, log_value[slot * candidates.peaks() + i] - d2 / two_sigma2);
    }
    return best;
  };

  // 1-2. Hypotheses and their unary terms.
  std::vector<JointHypotheses> hypotheses(joints);
  std::vector<Eigen::Vector3d> raw;
  std::vector<double> raw_unary;
  std::vector<int> order;
  for (int j = 0; j < joints; ++j) {
    JointHypotheses& h = hypotheses[j];
    for (int c = 0; c < num_cameras; ++c) {
      if (count_of(c, j) > 0) h.cameras.push_back(c);
    }
    if (h.cameras.size() < 2) continue;
    raw.clear();
    for (std::size_t a = 0; a < h.cameras.size(); ++a) {
      for (std::size_t b = a + 1; b < h.cameras.size(); ++b) {
        const int ca = h.cameras[a], cb = h.cameras[b];
        const int na = std::min(options_.pair_candidates, count_of(ca, j));
        const int nb = std::min(options_.pair_candidates, count_of(cb, j));
        const float* pa = candidates.Peaks(ca, frame, j);
        const float* pb = candidates.Peaks(cb, frame, j);
        for (int ia = 0; ia < na; ++ia) {
          for (int ib = 0; ib < nb; ++ib) {
            const PointObservation pair[2] = {{ca, {pa[3 * ia], pa[3 * ia + 1]}, 1.0},
                                              {cb, {pb[3 * ib], pb[3 * ib + 1]}, 1.0}};
            const Eigen::Vector2d pair_normalized[2] = {
                normalized[(static_cast<std::size_t>(ca) * joints + j) * pairs_k + ia],
                normalized[(static_cast<std::size_t>(cb) * joints + j) * pairs_k + ib]};
            Eigen::Vector3d x;
            if (triangulator_.TriangulateNormalized(pair, pair_normalized, &x)) raw.push_back(x);
          }
        }
      }
    }
    raw_unary.assign(raw.size(), 0.0);
    for (std::size_t k = 0; k < raw.size(); ++k) {
      for (const int c : h.cameras) raw_unary[k] += likelihood(c, j, project(c, raw[k]));
    }
    order.resize(raw.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int x, int y) { return raw_unary[x] > raw_unary[y]; });
    const double dedup2 = options_.dedup_distance * options_.dedup_distance;
    for (const int k : order) {
      if (static_cast<int>(h.points.size()) == options_.max_hypotheses) break;
      bool near = false;
      for (const auto& kept : h.points) near |= (kept - raw[k]).squaredNorm() < dedup2;
      if (near) continue;
      h.points.push_back(raw[k]);
      h.unary.push_back(raw_unary[k]);
    }
  }

  // 3. The forest of the joints with hypotheses, breadth first from each root.
  std::vector<int> parent(joints, -1), bfs;
  std::vector<const BonePrior*> prior_to_parent(joints, nullptr);
  std::vector<char> seen(joints, 0);
  for (int root = 0; root < joints; ++root) {
    if (seen[root] || hypotheses[root].points.empty()) continue;
    seen[root] = 1;
    std::size_t head = bfs.size();
    bfs.push_back(root);
    while (head < bfs.size()) {
      const int j = bfs[head++];
      for (const auto& [k, prior] : neighbours_[j]) {
        if (seen[k] || hypotheses[k].points.empty()) continue;
        seen[k] = 1;
        parent[k] = j;
        prior_to_parent[k] = prior;
        bfs.push_back(k);
      }
    }
  }
  // Leaves to roots: belief(j) = unary + messages from children; message to the parent's each
  // hypothesis = max over j's hypotheses of belief + bone term, remembering the best.
  std::vector<std::vector<double>> belief(joints);
  std::vector<std::vector<int>> best_child(joints);
  for (const int j : bfs) belief[j] = hypotheses[j].unary;
  for (auto it = bfs.rbegin(); it != bfs.rend(); ++it) {
    const int j = *it, p = parent[j];
    if (p < 0) continue;
    const auto& pj = hypotheses[j].points;
    const auto& pp = hypotheses[p].points;
    best_child[j].assign(pp.size(), 0);
    for (std::size_t hp = 0; hp < pp.size(); ++hp) {
      double best = -1e300;
      for (std::size_t hj = 0; hj < pj.size(); ++hj) {
        double v = belief[j][hj];
        if (prior_to_parent[j] != nullptr) {
          v += options_.bone_weight * prior_to_parent[j]->LogDensity((pp[hp] - pj[hj]).norm());
        }
        if (v > best) {
          best = v;
          best_child[j][hp] = static_cast<int>(hj);
        }
      }
      belief[p][hp] += best;
    }
  }
  // Roots to leaves: the MAP choice.
  std::vector<int> choice(joints, -1);
  for (const int j : bfs) {
    if (parent[j] < 0) {
      choice[j] = static_cast<int>(std::max_element(belief[j].begin(), belief[j].end()) - belief[j].begin());
    } else {
      choice[j] = best_child[j][choice[parent[j]]];
    }
  }

  // 4. Snap to the candidates and triangulate again.
  CorrectedFrame out;
  out.ok.assign(joints, 0);
  out.position.assign(joints, Eigen::Vector3d::Constant(std::nan("")));
  out.error_px.assign(joints, std::nan(""));
  out.score.assign(joints, std::nan(""));
  out.ncams.assign(joints, 0);
  out.chosen.assign(static_cast<std::size_t>(num_cameras) * joints, -2);
  out.pixel.assign(static_cast<std::size_t>(num_cameras) * joints, Eigen::Vector2f::Constant(std::nanf("")));
  const double snap2 = options_.snap_px * options_.snap_px;
  std::vector<PointObservation> snapped;
  for (int j = 0; j < joints; ++j) {
    if (choice[j] < 0) continue;
    const Eigen::Vector3d& x = hypotheses[j].points[choice[j]];
    snapped.clear();
    for (const int c : hypotheses[j].cameras) {
      const Eigen::Vector2d q = project(c, x);
      const float* peaks = candidates.Peaks(c, frame, j);
      int nearest = -1;
      double nearest_d2 = snap2;
      for (int i = 0; i < count_of(c, j); ++i) {
        const double d2 = (q - Eigen::Vector2d(peaks[3 * i], peaks[3 * i + 1])).squaredNorm();
        if (d2 <= nearest_d2) {
          nearest_d2 = d2;
          nearest = i;
        }
      }
      const std::size_t slot = static_cast<std::size_t>(c) * joints + j;
      out.chosen[slot] = nearest;
      if (nearest >= 0) {
        out.pixel[slot] = Eigen::Vector2f(peaks[3 * nearest], peaks[3 * nearest + 1]);
        snapped.push_back({c, out.pixel[slot].cast<double>(), peaks[3 * nearest + 2]});
      }
    }
    if (snapped.size() < 2) continue;  // fewer than two cameras agree: missing, never invented
    const TriangulatedPoint p = refiner_.Triangulate(snapped);
    if (!p.ok) continue;
    out.ok[j] = 1;
    out.position[j] = p.position;
    out.error_px[j] = p.error_px;
    out.score[j] = p.score;
    out.ncams[j] = p.num_used;
  }
  return out;
}

}  // namespace df3d
