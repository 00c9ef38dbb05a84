// Training the 2D network (torch-free interface): the paper's recipe on labelled experiments.
//
// Gaussian targets (sigma 1 heatmap pixel), L2 loss on every stack's maps (intermediate
// supervision), RMSprop, the learning rate x0.1 after `patience` epochs without a better
// validation loss, batch 8, augmentation with gamma brightness, zoom and rotation. Validation
// experiments are other animals than the training ones (split by folder). Every epoch writes
// OUT/last.pt and OUT/optimizer.pt (resumable), OUT/model.pt when the validation PCK is the best
// so far (as pytorch-pose keeps its most accurate checkpoint), and a row of OUT/training.csv.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "df3d/pose2d/model.h"
#include "df3d/pose2d/training_data.h"

namespace df3d {

struct TrainOptions {
  ModelShape shape;               // of a new network (ignored when resuming or fine-tuning)
  std::filesystem::path initial;  // start from this model file (fine-tuning); empty: random
  bool resume = false;            // continue OUT/last.pt with OUT/optimizer.pt
  int epochs = 20;
  int batch = 8;
  double learning_rate = 1e-4;
  int patience = 5;        // epochs without a better validation loss before lr x 0.1
  double sigma = 1.0;      // of the Gaussian targets, heatmap pixels
  int epoch_examples = 0;  // examples drawn per epoch (0: every training example once)
  int threads = 0;         // 0: every core
  unsigned seed = 1;
  AugmentOptions augment;
  std::string name;  // stored in the model file
};

struct EpochReport {
  int epoch = 0;
  double train_loss = 0;
  double val_loss = 0;
  double val_pck = 0;  // fraction of validation joints within 50 px (image pixels)
  double val_rmse_px = 0;
  double learning_rate = 0;
  double seconds = 0;
  bool best = false;  // the best so far (IsBetterEpoch): written to model.pt
};

// Whether an epoch's network replaces model.pt: a higher validation PCK than the best so far, or
// the same PCK and a lower validation loss than that model's (on synthetic flies the PCK stays
// at 0.999 for epochs on end, and a tie would otherwise go to whichever epoch came last).
bool IsBetterEpoch(double pck, double loss, double best_pck, double best_pck_loss);

// Trains into `out` (created). `report` is called after every epoch. Throws InputError for
// unusable input (no examples, a missing image, a model that does not match the labels).
std::vector<EpochReport> TrainNetwork(const TrainingSet& train, const TrainingSet& validation,
                                      const RigSetup& setup, const std::filesystem::path& out,
                                      const TrainOptions& options,
                                      const std::function<void(const EpochReport&)>& report);

}  // namespace df3d
