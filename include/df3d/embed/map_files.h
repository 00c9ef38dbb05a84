// A behaviour map on disk (`df3d embed`'s output folder, map/ inside it), and its pictures.
//
//   map/map.json              format, features (names, kind, cameras), wavelet, perplexity, grid
//   map/training_spectra.npy  float32 (T, features x frequencies), rows summing to 1
//   map/training_positions.npy float64 (T, 2)
//   map/density.npy           float64 (G, G), rows = y
//   map/regions.npy           int32 (G, G), watershed regions 1..R
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "df3d/embed/embed.h"

namespace df3d {

// What the features of a map are, so that --apply computes the same ones.
struct MapFeatures {
  std::string kind;                // "angles" (3D joint angles) or "2d" (2D poses)
  std::vector<std::string> names;  // one per feature
  std::vector<int> cameras;        // "2d": the cameras
};

void WriteBehaviourMap(const std::filesystem::path& dir, const BehaviourMap& map,
                       const MapFeatures& features);
// Throws InputError naming the file for a missing or inconsistent piece.
BehaviourMap ReadBehaviourMap(const std::filesystem::path& dir, MapFeatures* features);

// A density as a PNG (G x G, viridis, brightest = densest), with the regions' borders in white
// when `regions` is not empty.
void WriteDensityImage(const std::filesystem::path& path, const Eigen::ArrayXXd& density,
                       const Eigen::ArrayXXi& regions = {});

}  // namespace df3d
