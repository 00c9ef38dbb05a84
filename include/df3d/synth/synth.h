// `df3d synth`: a synthetic experiment with exact ground truth.
//
// DIR/images/              rendered frames (camera_{c}_img_{i}.jpg) or videos (camera_{c}.mp4)
// DIR/truth/               points3d.csv, points2d.csv (+ `visible`), calibration.toml, behaviour.csv
// DIR/calibration_rough.toml   the rig as a user would measure it
// DIR/df3d/pose2d/         with detections: points2d.csv (+ candidates.npy), manifest entry
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "df3d/synth/detections.h"
#include "df3d/synth/render.h"

namespace df3d::synth {

struct SynthOptions {
  std::filesystem::path out;
  // Frames to make; -1: 100, or the whole 9 s trial for behaviour "trial".
  int frames = -1;
  std::uint64_t seed = 1;
  // forward, backward, groom, rest, or trial (an optogenetic trial of `genotype`).
  std::string behaviour = "forward";
  std::string genotype = "control";  // MDN, aDN or control
  std::string rig = "rig_deepfly3d.toml";
  bool video = false;               // one mp4 per camera instead of images
  bool images = true;               // false: truth and detections only
  std::string detections = "none";  // none, noisy or candidates
  bool force = false;               // replace an existing, non-empty DIR
  int threads = 0;                  // 0: every core
  int jpeg_quality = 92;
  RenderOptions render;
  NoisyOptions noisy;
  CandidateOptions candidates;
};

struct SynthSummary {
  int frames = 0;
  int cameras = 0;
  int images_written = 0;
  double visible_fraction = 0.0;  // of joint x camera x frame
  double seconds = 0.0;
};

// Writes the experiment into a temporary folder and renames it to options.out when complete.
// Throws InputError for bad options or an existing non-empty folder (unless force).
SynthSummary RunSynth(const SynthOptions& options);

}  // namespace df3d::synth
