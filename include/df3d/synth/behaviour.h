// Behaviours of the synthetic fly as joint-angle generators, and the optogenetic trial of the
// paper: 2 s baseline, 5 s stimulation, 2 s after.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "df3d/synth/fly.h"

namespace df3d::synth {

enum class Behaviour { kForward, kBackward, kGroom, kRest };

const char* BehaviourName(Behaviour behaviour);  // "forward", "backward", "groom", "rest"
std::optional<Behaviour> ParseBehaviour(std::string_view name);

// A stretch of one behaviour.
struct Bout {
  int start_frame = 0;
  int num_frames = 0;
  Behaviour behaviour = Behaviour::kRest;
  double frequency_hz = 0.0;  // step or grooming frequency
  bool stimulation = false;   // the LED is on
};

struct TrialOptions {
  double baseline_s = 2.0;     // before the LED
  double stimulation_s = 5.0;  // LED on
  double after_s = 2.0;        // after the LED
};

// One behaviour for `frames` frames.
std::vector<Bout> PlanBehaviour(Behaviour behaviour, int frames, double fps, std::uint64_t seed);

// An optogenetic trial: during stimulation the genotype's behaviour ("MDN": backward walking,
// "aDN": antennal grooming, "control": forward walking), otherwise a random mix of bouts.
// `frames` < 0 takes the whole trial. Throws InputError for an unknown genotype.
std::vector<Bout> PlanTrial(const std::string& genotype, int frames, double fps, std::uint64_t seed,
                            const TrialOptions& options = {});

// The pose at every frame, with smooth transitions between bouts and a little drift.
std::vector<FlyPose> GeneratePoses(const std::vector<Bout>& bouts, double fps, std::uint64_t seed);

// Behaviour and stimulation of every frame, from the bouts.
struct FrameLabel {
  Behaviour behaviour;
  bool stimulation;
};
std::vector<FrameLabel> LabelFrames(const std::vector<Bout>& bouts);

}  // namespace df3d::synth
