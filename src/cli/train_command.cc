// df3d train: the 2D network from labelled experiments; df3d eval2d: its accuracy on labels.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/pose2d/evaluate.h"
#include "df3d/pose2d/self_labels.h"
#include "df3d/pose2d/train.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct TrainCommandOptions {
  std::vector<std::string> data, validation;
  std::string out, rig, labels;
  TrainOptions train;
  bool no_augment = false;
};

TrainingSet LoadSet(const std::vector<std::string>& experiments, const RigSetup& setup, int network_joints,
                    const std::string& labels) {
  TrainingSet set;
  for (const std::string& dir : experiments) {
    const Experiment e = DiscoverExperiment(dir, setup.rig);
    const fs::path file = FindLabels(dir, labels);
    const std::size_t before = set.examples.size();
    AddExamples(set, e, ReadLabels(file, setup), setup, network_joints);
    spdlog::info("train: {}: {} examples from {}", dir, set.examples.size() - before, file.string());
  }
  return set;
}

int RunTrain(TrainCommandOptions options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const RigSetup setup = LoadCommandRig(options.rig, config);
  if (options.data.empty()) ThrowInputError("train: no --data experiments");
  // Split by animal: without --val, the last experiment validates.
  if (options.validation.empty() && options.data.size() > 1) {
    options.validation.push_back(options.data.back());
    options.data.pop_back();
  }
  const int joints = options.train.shape.joints;
  const TrainingSet train = LoadSet(options.data, setup, joints, options.labels);
  const TrainingSet validation = LoadSet(options.validation, setup, joints, options.labels);
  options.train.augment.enabled = !options.no_augment;
  out << fmt::format("training on {} examples ({} experiments), validating on {} ({})\n",
                     train.examples.size(), options.data.size(), validation.examples.size(),
                     options.validation.size());
  out << "epoch  train_loss    val_loss  val_PCK@50  val_RMSE_px        lr   seconds\n";
  out.flush();
  TrainNetwork(train, validation, setup, options.out, options.train, [&](const EpochReport& r) {
    out << fmt::format("{:5d} {:11.3e} {:11.3e} {:11.4f} {:12.2f} {:9.1e} {:9.1f}{}\n", r.epoch, r.train_loss,
                       r.val_loss, r.val_pck, r.val_rmse_px, r.learning_rate, r.seconds, r.best ? "  *" : "");
    out.flush();
  });
  out << "wrote " << (fs::path(options.out) / "model.pt").string() << " (best validation PCK)\n";
  return kExitOk;
}

struct Eval2dOptions {
  std::string experiment, labels, points2d, rig;
  double threshold = 50.0;
};

int RunEval2d(const Eval2dOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path points = options.points2d.empty()
                              ? fs::path(options.experiment) / "df3d" / "pose2d" / "points2d.csv"
                              : fs::path(options.points2d);
  if (!fs::exists(points)) ThrowInputError("{}: no such file (run `df3d pose2d` first)", points.string());
  Points2DReadOptions read;
  read.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadPoints2D(points, setup.skeleton, read);
  const fs::path labels_file = FindLabels(options.experiment, options.labels);
  const std::vector<Detection2D> labels = ReadLabels(labels_file, setup);
  const Evaluation2D eval = Evaluate2D(detections, labels, setup.skeleton);
  if (eval.labels == 0) ThrowInputError("{}: no labels of evaluated joints", labels_file.string());
  out << fmt::format("{} against {}: {} labels ({} without a detection)\n", points.string(),
                     labels_file.string(), eval.labels, eval.missing);
  out << fmt::format("PCK@{:g}px {:.4f}  RMSE {:.2f} px  median {:.2f} px\n", options.threshold,
                     eval.errors.Pck(options.threshold), eval.errors.Rmse(), eval.errors.Median());
  out << fmt::format("{:<20} {:>7} {:>9} {:>9}\n", "joint", "labels", "PCK", "RMSE_px");
  for (int j = 0; j < setup.skeleton.num_joints(); ++j) {
    const PoseErrors e = eval.errors.OfJoint(j);
    if (e.count() == 0) continue;
    out << fmt::format("{:<20} {:>7} {:>9.4f} {:>9.2f}\n", setup.skeleton.joint_name(j), e.count(),
                       e.Pck(options.threshold), e.Rmse());
  }
  return kExitOk;
}

struct LabelsOptions {
  std::string experiment, calibration, points3d, rig;
  SelfLabelOptions labels;
};

int RunLabels(LabelsOptions options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path exp = options.experiment;
  if (options.points3d.empty()) options.points3d = (exp / "df3d" / "pose3d" / "points3d.csv").string();
  if (options.calibration.empty())
    options.calibration = (exp / "df3d" / "calibration" / "calibration.toml").string();
  for (const std::string& f : {options.points3d, options.calibration}) {
    if (!fs::exists(f))
      ThrowInputError("{}: no such file (run `df3d calibrate` and `df3d correct` first)", f);
  }
  const SelfLabels labels = MakeSelfLabels(ReadPoints3D(options.points3d, setup.skeleton),
                                           ReadCalibration(options.calibration), setup, options.labels);
  if (labels.frames_kept == 0) {
    ThrowInputError("{}: no frame has every joint within {} px in {}+ cameras: no labels written",
                    options.points3d, options.labels.max_error_px, options.labels.min_cameras);
  }
  const fs::path file = exp / "df3d" / "labels" / "labels.csv";
  fs::create_directories(file.parent_path());
  WritePoints2D(file, labels.labels, setup.skeleton);
  out << fmt::format("{} of {} frames reproject within {} px: {} labels in {}\n", labels.frames_kept,
                     labels.frames, options.labels.max_error_px, labels.labels.size(), file.string());
  return kExitOk;
}

}  // namespace

Command AddLabelsCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto o = std::make_shared<LabelsOptions>();
  CLI::App* c = app.add_subcommand(
      "labels",
      "Self-supervision: frames whose corrected 3D pose reprojects well become 2D labels (df3d/labels/)");
  c->add_option("experiment", o->experiment, "Experiment folder, after `df3d correct`")->required();
  c->add_option("--points3d", o->points3d, "3D poses (default: df3d/pose3d/points3d.csv)");
  c->add_option("--calibration", o->calibration, "Calibration (default: df3d/calibration/calibration.toml)");
  c->add_option("--max-error-px", o->labels.max_error_px, "Largest mean reprojection error of a joint")
      ->capture_default_str();
  c->add_option("--min-cameras", o->labels.min_cameras, "Fewest cameras behind a joint")
      ->capture_default_str();
  AddRigOption(c, &o->rig);
  return {c, [o, &global, &out] { return RunLabels(*o, global, out); }};
}

Command AddTrainCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto o = std::make_shared<TrainCommandOptions>();
  CLI::App* c = app.add_subcommand("train",
                                   "Train the Stacked Hourglass on labelled experiments (synthetic truth, "
                                   "annotations, or `correct`'s output)");
  c->add_option("--data", o->data, "Training experiments (the last validates unless --val is given)")
      ->required();
  c->add_option("--val", o->validation, "Validation experiments (other animals)");
  c->add_option("--out", o->out, "Output folder: model.pt, last.pt, optimizer.pt, training.csv")->required();
  c->add_option(
      "--labels", o->labels,
      "Labels file for every experiment (default: truth/points2d.csv, else df3d/labels/labels.csv)");
  c->add_option("--stacks", o->train.shape.stacks, "Hourglasses (new network)")->capture_default_str();
  c->add_option("--blocks", o->train.shape.blocks, "Bottlenecks per residual (new network)")
      ->capture_default_str();
  c->add_option("--features", o->train.shape.features, "Hourglass width (new network)")
      ->capture_default_str();
  c->add_option("--inplanes", o->train.shape.inplanes, "Stem width (new network)")->capture_default_str();
  c->add_option("--initial", o->train.initial, "Start from this model (fine-tuning)");
  c->add_flag("--resume", o->train.resume, "Continue OUT/last.pt where it stopped");
  c->add_option("--epochs", o->train.epochs, "Epochs (in all, when resuming)")->capture_default_str();
  c->add_option("--epoch-examples", o->train.epoch_examples, "Examples per epoch (0: all once)")
      ->capture_default_str();
  c->add_option("--batch", o->train.batch, "Batch size")->capture_default_str();
  c->add_option("--lr", o->train.learning_rate, "RMSprop learning rate")->capture_default_str();
  c->add_option("--patience", o->train.patience, "Epochs without improvement before lr x 0.1")
      ->capture_default_str();
  c->add_option("--threads", o->train.threads, "CPU threads (0: every core)")->capture_default_str();
  c->add_option("--seed", o->train.seed, "Seed of the shuffling and augmentation")->capture_default_str();
  c->add_option("--name", o->train.name, "Name stored in the model");
  c->add_flag("--no-augment", o->no_augment, "No gamma, zoom or rotation");
  AddRigOption(c, &o->rig);
  return {c, [o, &global, &out] { return RunTrain(*o, global, out); }};
}

Command AddEval2dCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto o = std::make_shared<Eval2dOptions>();
  CLI::App* c = app.add_subcommand(
      "eval2d",
      "PCK and RMSE of 2D detections against labels (without body_coxa and coxa_femur, as the paper)");
  c->add_option("experiment", o->experiment, "Experiment folder")->required();
  c->add_option("--labels", o->labels,
                "Labels, points2d.csv format (default: truth/points2d.csv, else df3d/labels/labels.csv)");
  c->add_option("--points2d", o->points2d, "Detections (default: df3d/pose2d/points2d.csv)");
  c->add_option("--threshold", o->threshold, "PCK threshold, pixels")->capture_default_str();
  AddRigOption(c, &o->rig);
  return {c, [o, &global, &out] { return RunEval2d(*o, global, out); }};
}

}  // namespace df3d::cli
