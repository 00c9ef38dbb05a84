// df3d synth: a synthetic experiment with exact ground truth.
#include <memory>

#include "commands.h"
#include "df3d/synth/synth.h"
#include "df3d/util/error.h"

namespace df3d::cli {

Command AddSynthCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<synth::SynthOptions>();
  auto no_images = std::make_shared<bool>(false);
  CLI::App* command = app.add_subcommand(
      "synth",
      "Make a synthetic experiment: rendered images of a kinematic fly on the rig, exact 3D and 2D "
      "truth, true and roughly measured calibrations, and optionally detections");
  command->add_option("--out", options->out, "Experiment folder to create")->required();
  command->add_option("--frames", options->frames, "Frames (default 100; a trial is 9 s at the rig's rate)");
  command->add_option("--seed", options->seed, "Random seed: the same seed gives the same experiment");
  command->add_option("--behaviour", options->behaviour, "forward, backward, groom, rest or trial")
      ->capture_default_str();
  command->add_option("--genotype", options->genotype, "For a trial: MDN, aDN or control")
      ->capture_default_str();
  command->add_option("--rig", options->rig, "Rig description")->capture_default_str();
  command->add_flag("--video", options->video, "One mp4 per camera instead of images");
  command->add_flag("--no-images", *no_images, "Only truth and detections, no images");
  command->add_option("--detections", options->detections, "none, noisy or candidates")
      ->capture_default_str();
  command->add_option("--threads", options->threads, "Threads (0: every core)");
  command->add_flag("--force", options->force, "Replace an existing, non-empty output folder");
  return {command, [options, no_images, &global, &out] {
            (void)global;
            options->images = !*no_images;
            const synth::SynthSummary summary = synth::RunSynth(*options);
            out << "wrote " << options->out.string() << ": " << summary.frames << " frames x "
                << summary.cameras << " cameras, " << summary.images_written << " images, "
                << static_cast<int>(100.0 * summary.visible_fraction + 0.5) << "% of joints visible\n";
            return kExitOk;
          }};
}

}  // namespace df3d::cli
