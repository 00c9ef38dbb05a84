// Bone-length priors of the pictorial structures (paper, Eq. 8): a Gaussian per bone, and a Beta
// distribution for the distal bones (tibia-tarsus, tarsus-tip), whose apparent length varies the
// most; learned by maximum likelihood from the confident frames of the experiment.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "df3d/geometry/skeleton.h"
#include "df3d/io/points3d.h"

namespace df3d {

struct BonePrior {
  int parent = 0;  // joints of the bone
  int child = 0;
  bool beta = false;
  // Gaussian: mean and standard deviation (world units).
  double mean = 0.0;
  double sd = 0.0;
  // Beta on length / scale, in (0, 1).
  double alpha = 0.0;
  double beta_b = 0.0;
  double scale = 0.0;
  int samples = 0;  // confident frames it was learned from

  // log density of a bone of `length` (up to a constant the same for all lengths). For a Beta
  // prior, call Tabulate() first: the density is read from a table (it is evaluated k^2 times per
  // bone and frame).
  double LogDensity(double length) const;
  void Tabulate();

 private:
  std::vector<double> table_;  // Beta log density at x = (i + 0.5) / size
};

struct PriorOptions {
  // A frame's bone is confident when both ends reproject within this (pixels) in 3 or more cameras.
  double confident_error_px = 4.0;
  int min_samples = 20;  // fewer confident samples: the bone gets no prior
  // Joint name suffixes whose bone to the parent gets a Beta prior.
  std::vector<std::string> beta_children = {"tibia_tarsus", "tarsus_tip"};
  double min_sd = 0.005;  // world units
};

// One prior per bone of the skeleton, from the confident frames of a plain triangulation; a bone
// and its mirror image share one. Bones with too few samples are left out.
std::vector<BonePrior> LearnBonePriors(const Points3D& points, const Skeleton& skeleton,
                                       const PriorOptions& options);

// The `bone_priors` of a report.json an earlier `df3d correct` wrote (learned on a long, clean
// recording and reused). Throws InputError naming the file and entry for an unknown bone or a
// missing or non-positive value.
std::vector<BonePrior> ReadBonePriors(const std::filesystem::path& path, const Skeleton& skeleton);

}  // namespace df3d
