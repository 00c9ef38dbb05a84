// Watershed segmentation of a 2D image by priority flooding from its regional minima, matching
// skimage.segmentation.watershed(image) with its defaults (markers = regional minima with
// 4-connectivity, flooding with 4-connectivity, no watershed line) pixel for pixel: every pixel
// gets a region.
#pragma once

#include <Eigen/Core>

namespace df3d {

// Regional minima of `image`: connected (4-neighbour) plateaus of equal value whose every
// neighbour outside the plateau is higher, labelled 1..M in row-major order of their first pixel;
// 0 elsewhere. As skimage.morphology.local_minima does, values are compared after the map
// v -> 1 - v rounded to double, so values too close to tell apart there (e.g. tiny densities
// next to 0) count as equal. An image whose values are all equal (so mapped) has no minimum.
// Throws InputError for a NaN pixel.
Eigen::ArrayXXi RegionalMinima(const Eigen::ArrayXXd& image);

// Labels 1..M for every pixel of `image` (M = number of regional minima; all 0 when M = 0, as in
// skimage). Pixels are flooded from the minima in order of (value, time of entry into the queue),
// with skimage's binary heap, so that ties on plateaus break the same way; a pixel takes the
// label of the neighbour that queued it. Behaviour maps call it on the negated density, so each
// region is a density peak's basin. Throws InputError for a NaN pixel.
Eigen::ArrayXXi Watershed(const Eigen::ArrayXXd& image);

}  // namespace df3d
