// Out-of-sample placement of new frames on an existing t-SNE map, as MotionMapper re-embeds every
// frame against its training set: a new frame's affinities to the training frames (KL divergences,
// calibrated to the map's perplexity) are fixed, and its 2D position minimises the t-SNE cost
// KL(p || q) with the training frames' positions held still.
#pragma once

#include <memory>

#include "df3d/embed/affinities.h"
#include "df3d/embed/tsne.h"

namespace df3d {

struct ReembedOptions {
  double perplexity = 35.0;  // as the map's t-SNE
  int neighbours = 105;      // training frames a new frame is tied to (3 x perplexity)
  int iterations = 100;      // gradient steps per frame at most
  int threads = 0;           // 0 = every core
};

class Reembedder {
 public:
  // `training` (T x D spectra, rows summing to 1) and their positions `map` (T x 2).
  Reembedder(const Spectra& training, Embedding map, const ReembedOptions& options);
  ~Reembedder();
  Reembedder(const Reembedder&) = delete;
  Reembedder& operator=(const Reembedder&) = delete;

  // Positions of `frames` (N x D spectra, rows summing to 1) on the map.
  Embedding Place(const Spectra& frames) const;

 private:
  struct Field;
  std::unique_ptr<KlReferences> training_;  // the training spectra, prepared for KlNeighbours once
  Embedding map_;
  ReembedOptions options_;
  std::unique_ptr<Field> field_;  // the training frames' kernel sums, interpolated
};

}  // namespace df3d
