#include "df3d/synth/behaviour.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "df3d/util/error.h"

namespace df3d::synth {
namespace {

LegAngles Standing(int pair) { return StandingPose().legs[pair]; }

double SmoothStep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

// Tripod gait: RF, LM, RH in phase; LF, RM, LH half a cycle later. `direction` +1 forward.
FlyPose Walk(double t, double frequency, double direction) {
  FlyPose pose;
  constexpr double kDuty = 0.6;                                 // fraction of the cycle in stance
  constexpr std::array<double, 3> kSwing = {20.0, 16.0, 16.0};  // yaw amplitude per pair
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const int pair = leg % 3;
    const bool tripod_a = leg == kRF || leg == kLM || leg == kRH;
    double cycle = frequency * t + (tripod_a ? 0.0 : 0.5);
    cycle -= std::floor(cycle);
    double yaw, lift = 0.0;
    if (cycle < kDuty) {
      yaw = 1.0 - 2.0 * cycle / kDuty;  // stance: the leg sweeps back, the ball turns
    } else {
      const double q = (cycle - kDuty) / (1.0 - kDuty);
      yaw = -1.0 + 2.0 * SmoothStep(q);
      lift = std::sin(M_PI * q);
    }
    LegAngles a = Standing(pair);
    a.yaw += direction * kSwing[pair] * yaw;
    a.coxa += 10.0 * lift;  // at the top of the swing the tarsus is about 0.2 above the ball
    a.femur += 10.0 * lift;
    a.tibia -= 30.0 * lift;
    a.tarsus += 15.0 * lift;
    pose.legs[leg] = a;
  }
  return pose;
}

// Antennal grooming: the front legs raised to the head, their tibiae sweeping the antennae
// alternately; the other legs stand.
FlyPose Groom(double t, double frequency) {
  FlyPose pose;
  for (int leg = 0; leg < kNumLegs; ++leg) pose.legs[leg] = Standing(leg % 3);
  for (const int leg : {static_cast<int>(kRF), static_cast<int>(kLF)}) {
    const double phase = 2.0 * M_PI * frequency * t + (leg == kRF ? 0.0 : M_PI);
    LegAngles& a = pose.legs[leg];
    a.yaw = 22.0 + 5.0 * std::sin(phase);  // the leg plane turned to point ahead
    a.coxa = 10.0;
    a.femur = 80.0 + 8.0 * std::sin(phase);  // femur raised in front of the head
    a.tibia = -140.0 + 25.0 * std::sin(phase + 0.6);
    a.tarsus = -30.0 + 15.0 * std::sin(phase + 1.2);
  }
  pose.head_pitch = 12.0 + 4.0 * std::sin(2.0 * M_PI * frequency * t);
  return pose;
}

FlyPose Rest() { return StandingPose(); }

FlyPose PoseOf(const Bout& bout, double t) {
  switch (bout.behaviour) {
    case Behaviour::kForward:
      return Walk(t, bout.frequency_hz, 1.0);
    case Behaviour::kBackward:
      return Walk(t, bout.frequency_hz, -1.0);
    case Behaviour::kGroom:
      return Groom(t, bout.frequency_hz);
    default:
      return Rest();
  }
}

// Visits every angle of a pose (legs, head, abdomen) together with another pose's.
template <typename F>
void ForEachAngle(FlyPose& a, const FlyPose& b, F f) {
  for (int leg = 0; leg < kNumLegs; ++leg) {
    f(a.legs[leg].yaw, b.legs[leg].yaw);
    f(a.legs[leg].coxa, b.legs[leg].coxa);
    f(a.legs[leg].femur, b.legs[leg].femur);
    f(a.legs[leg].tibia, b.legs[leg].tibia);
    f(a.legs[leg].tarsus, b.legs[leg].tarsus);
  }
  f(a.head_pitch, b.head_pitch);
  f(a.head_yaw, b.head_yaw);
  f(a.abdomen_pitch, b.abdomen_pitch);
}

double Frequency(Behaviour behaviour, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> walk(8.0, 12.0), groom(5.0, 8.0);
  if (behaviour == Behaviour::kForward || behaviour == Behaviour::kBackward) return walk(rng);
  if (behaviour == Behaviour::kGroom) return groom(rng);
  return 0.0;
}

// Random bouts of 0.4-1.2 s covering [start, end).
void AddRandomMix(std::vector<Bout>& bouts, int start, int end, double fps, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> length_s(0.4, 1.2);
  std::discrete_distribution<int> pick({35.0, 5.0, 20.0, 40.0});  // forward, backward, groom, rest
  for (int frame = start; frame < end;) {
    const int length = std::min(end - frame, std::max(1, static_cast<int>(std::lround(length_s(rng) * fps))));
    const auto behaviour = static_cast<Behaviour>(pick(rng));
    bouts.push_back({frame, length, behaviour, Frequency(behaviour, rng), false});
    frame += length;
  }
}

}  // namespace

const char* BehaviourName(Behaviour behaviour) {
  switch (behaviour) {
    case Behaviour::kForward:
      return "forward";
    case Behaviour::kBackward:
      return "backward";
    case Behaviour::kGroom:
      return "groom";
    default:
      return "rest";
  }
}

std::optional<Behaviour> ParseBehaviour(std::string_view name) {
  for (const auto b : {Behaviour::kForward, Behaviour::kBackward, Behaviour::kGroom, Behaviour::kRest}) {
    if (name == BehaviourName(b)) return b;
  }
  return std::nullopt;
}

std::vector<Bout> PlanBehaviour(Behaviour behaviour, int frames, double fps, std::uint64_t seed) {
  (void)fps;
  std::mt19937_64 rng(seed ^ 0x5eedb0u);
  return {Bout{0, frames, behaviour, Frequency(behaviour, rng), false}};
}

std::vector<Bout> PlanTrial(const std::string& genotype, int frames, double fps, std::uint64_t seed,
                            const TrialOptions& options) {
  Behaviour stimulated;
  if (genotype == "MDN") {
    stimulated = Behaviour::kBackward;
  } else if (genotype == "aDN") {
    stimulated = Behaviour::kGroom;
  } else if (genotype == "control") {
    stimulated = Behaviour::kForward;
  } else {
    ThrowInputError("unknown genotype '{}' (expected MDN, aDN or control)", genotype);
  }
  const int on = static_cast<int>(std::lround(options.baseline_s * fps));
  const int off = on + static_cast<int>(std::lround(options.stimulation_s * fps));
  const int total = off + static_cast<int>(std::lround(options.after_s * fps));
  const int end = frames < 0 ? total : frames;
  std::mt19937_64 rng(seed ^ 0x7121a1u);
  std::vector<Bout> bouts;
  AddRandomMix(bouts, 0, std::min(on, end), fps, rng);
  if (end > on) bouts.push_back({on, std::min(off, end) - on, stimulated, Frequency(stimulated, rng), true});
  AddRandomMix(bouts, off, end, fps, rng);
  return bouts;
}

std::vector<FlyPose> GeneratePoses(const std::vector<Bout>& bouts, double fps, std::uint64_t seed) {
  constexpr double kTransitionS = 0.15;
  constexpr double kDriftDegrees = 1.5;  // stationary spread of the drift
  constexpr double kDriftTimeS = 0.8;    // its correlation time
  std::vector<FlyPose> poses;
  std::mt19937_64 rng(seed ^ 0xd21f7u);
  std::normal_distribution<double> normal(0.0, 1.0);
  FlyPose drift;
  ForEachAngle(drift, drift, [](double& a, const double&) { a = 0.0; });
  const double decay = std::exp(-1.0 / (fps * kDriftTimeS));
  const double kick = kDriftDegrees * std::sqrt(1.0 - decay * decay);
  for (std::size_t b = 0; b < bouts.size(); ++b) {
    const Bout& bout = bouts[b];
    for (int i = 0; i < bout.num_frames; ++i) {
      const double t = i / fps;
      FlyPose pose = PoseOf(bout, t);
      if (b > 0 && t < kTransitionS) {
        // Keep the previous bout going and fade it out.
        const Bout& previous = bouts[b - 1];
        const FlyPose before = PoseOf(previous, (previous.num_frames + i) / fps);
        const double w = SmoothStep(t / kTransitionS);
        ForEachAngle(pose, before, [w](double& a, const double& p) { a = w * a + (1.0 - w) * p; });
      }
      ForEachAngle(drift, drift, [&](double& d, const double&) { d = decay * d + kick * normal(rng); });
      ForEachAngle(pose, drift, [](double& a, const double& d) { a += d; });
      poses.push_back(pose);
    }
  }
  return poses;
}

std::vector<FrameLabel> LabelFrames(const std::vector<Bout>& bouts) {
  std::vector<FrameLabel> labels;
  for (const auto& bout : bouts)
    labels.insert(labels.end(), bout.num_frames, {bout.behaviour, bout.stimulation});
  return labels;
}

}  // namespace df3d::synth
