#include "df3d/pose2d/train.h"

#include <ATen/Parallel.h>
#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <thread>

#include "df3d/pose2d/evaluate.h"
#include "df3d/pose2d/peaks.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "hourglass.h"
#include "input_plane.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// A batch as tensors: inputs (B, 3, H, W) channels-last, targets (B, J, h, w), weights (B, J, 1, 1).
struct Batch {
  torch::Tensor input, target, weight;
  std::vector<PreparedExample> prepared;
};

class Loader {
 public:
  explicit Loader(const TrainingSet& set) : set_(set) {
    for (const Experiment& e : set.experiments) readers_.push_back(std::make_unique<FrameReader>(e));
  }
  Batch Load(const std::vector<std::size_t>& indices, const ModelInfo& info, const AugmentOptions& augment,
             std::mt19937* rng, double sigma) {
    const int n = static_cast<int>(indices.size()), in_h = info.input_height, in_w = info.input_width;
    const int joints = info.shape.joints, map_h = in_h / 4, map_w = in_w / 4;
    Batch b;
    torch::Tensor grey = torch::empty({n, 1, in_h, in_w}, torch::kFloat32);
    b.target = torch::empty({n, joints, map_h, map_w}, torch::kFloat32);
    b.weight = torch::empty({n, joints, 1, 1}, torch::kFloat32);
    const float mean = static_cast<float>(info.input_mean);
    for (int i = 0; i < n; ++i) {
      const TrainingExample& ex = set_.examples[indices[i]];
      const cv::Mat image = readers_[ex.experiment]->Read(ex.camera, ex.frame);
      b.prepared.push_back(PrepareExample(image, ex, info, augment, rng));
      const cv::Mat& in = b.prepared.back().input;
      pose2d::WriteInputPlane(in, mean, grey.data_ptr<float>() + static_cast<std::size_t>(i) * in_h * in_w);
      GaussianTargets(b.prepared.back(), map_h, map_w, sigma,
                      b.target.data_ptr<float>() + static_cast<std::size_t>(i) * joints * map_h * map_w,
                      b.weight.data_ptr<float>() + static_cast<std::size_t>(i) * joints);
    }
    b.input = grey.expand({n, 3, in_h, in_w}).contiguous(torch::MemoryFormat::ChannelsLast);
    return b;
  }

 private:
  const TrainingSet& set_;
  std::vector<std::unique_ptr<FrameReader>> readers_;
};

// Mean squared error over the labelled maps.
torch::Tensor MaskedMse(const torch::Tensor& out, const Batch& b) {
  const double pixels = static_cast<double>(out.size(2) * out.size(3));
  const torch::Tensor labelled = b.weight.sum().clamp_min(1.0);
  return ((out - b.target).pow(2) * b.weight).sum() / (labelled * pixels);
}

struct Validation {
  double loss = 0, pck = 0, rmse = 0;
};

Validation Validate(pose2d::HourglassNet& net, Loader& loader, const TrainingSet& set, const ModelInfo& info,
                    const RigSetup& setup, int batch) {
  Validation v;
  if (set.examples.empty()) return v;
  net->eval();
  torch::NoGradGuard no_grad;
  PoseErrors errors;
  double loss = 0;
  int batches = 0;
  const std::vector<int>& mirror = setup.skeleton.mirror();
  for (std::size_t b0 = 0; b0 < set.examples.size(); b0 += batch) {
    std::vector<std::size_t> idx(std::min<std::size_t>(batch, set.examples.size() - b0));
    std::iota(idx.begin(), idx.end(), b0);
    const Batch b = loader.Load(idx, info, {}, nullptr, 1.0);
    const torch::Tensor out = net->forward(b.input).back().contiguous();
    loss += MaskedMse(out, b).item<double>();
    ++batches;
    const int map_h = static_cast<int>(out.size(2)), map_w = static_cast<int>(out.size(3));
    const float* maps = out.data_ptr<float>();
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const TrainingExample& ex = set.examples[idx[i]];
      const Experiment& e = set.experiments[ex.experiment];
      for (int m = 0; m < info.shape.joints; ++m) {
        if (!std::isfinite(ex.x[m])) continue;
        const int joint = ex.flipped ? mirror[m] : m;
        if (!EvaluatedJoint(setup.skeleton.joint_name(joint))) continue;
        PeakOptions one;
        one.peaks = 1;
        const Peak p = FindPeaks(maps + (i * info.shape.joints + m) * map_h * map_w, map_h, map_w, one).at(0);
        double x = MapToImage(p.x, map_w, e.width);
        if (ex.flipped) x = e.width - 1 - x;
        errors.Add(joint, std::hypot(x - ex.x[m], MapToImage(p.y, map_h, e.height) - ex.y[m]));
      }
    }
  }
  net->train();
  v.loss = loss / std::max(1, batches);
  v.pck = errors.Pck(50.0);
  v.rmse = errors.Rmse();
  return v;
}

void SetLearningRate(torch::optim::RMSprop& optimizer, double lr) {
  for (auto& group : optimizer.param_groups())
    static_cast<torch::optim::RMSpropOptions&>(group.options()).lr(lr);
}

}  // namespace

bool IsBetterEpoch(double pck, double loss, double best_pck, double best_pck_loss) {
  // The same validation joints every epoch: PCKs are equal or 1/n apart (1e-9 absorbs rounding).
  if (pck > best_pck + 1e-9) return true;
  return pck > best_pck - 1e-9 && loss < best_pck_loss;
}

std::vector<EpochReport> TrainNetwork(const TrainingSet& train, const TrainingSet& validation,
                                      const RigSetup& setup, const fs::path& out, const TrainOptions& options,
                                      const std::function<void(const EpochReport&)>& report) {
  if (train.examples.empty()) ThrowInputError("train: no labelled examples in the training experiments");
  if (options.batch < 1 || options.epochs < 1) ThrowInputError("train: batch and epochs must be >= 1");
  at::set_num_threads(options.threads > 0
                          ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  torch::manual_seed(options.seed);
  fs::create_directories(out);
  const fs::path last = out / "last.pt", state_file = out / "train_state.json";

  ModelInfo info;
  pose2d::HourglassNet net{nullptr};
  // best_loss drives the learning rate; best_pck, then the loss of that model (best_pck_loss),
  // which epoch is model.pt (as pytorch-pose keeps its most accurate checkpoint).
  nlohmann::json state = {{"epoch", 0},
                          {"best_loss", 1e300},
                          {"best_pck", -1.0},
                          {"best_pck_loss", 1e300},
                          {"lr", options.learning_rate},
                          {"stale", 0}};
  if (options.resume) {
    if (!fs::exists(last) || !fs::exists(state_file)) {
      ThrowInputError("{}: nothing to resume (no last.pt and train_state.json)", out.string());
    }
    net = pose2d::LoadModel(last, &info);
    state = nlohmann::json::parse(ReadTextFile(state_file));
  } else if (!options.initial.empty()) {
    net = pose2d::LoadModel(options.initial, &info);
  } else {
    info.shape = options.shape;
    net = pose2d::HourglassNet(info.shape);
  }
  info.name = options.name.empty() ? info.name : options.name;
  const int joints = info.shape.joints;
  if (!train.examples.empty() && static_cast<int>(train.examples[0].x.size()) != joints) {
    ThrowInputError("train: the labels have {} maps per example, the model {}", train.examples[0].x.size(),
                    joints);
  }
  for (auto& p : net->parameters()) {
    if (p.dim() == 4) p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
  }
  net->train();
  torch::optim::RMSprop optimizer(net->parameters(), torch::optim::RMSpropOptions(state["lr"].get<double>()));
  if (options.resume && fs::exists(out / "optimizer.pt"))
    torch::load(optimizer, (out / "optimizer.pt").string());

  Loader train_loader(train), val_loader(validation);
  std::mt19937 rng(options.seed + 7919u * state["epoch"].get<unsigned>());
  std::vector<EpochReport> reports;
  const std::size_t per_epoch = options.epoch_examples > 0 ? options.epoch_examples : train.examples.size();
  for (int epoch = state["epoch"].get<int>() + 1; epoch <= options.epochs; ++epoch) {
    const auto start = Clock::now();
    std::vector<std::size_t> order(train.examples.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    while (order.size() < per_epoch)
      order.insert(order.end(), order.begin(),
                   order.begin() + std::min(order.size(), per_epoch - order.size()));
    order.resize(per_epoch);
    double loss_sum = 0;
    int batches = 0;
    for (std::size_t b0 = 0; b0 < order.size(); b0 += options.batch) {
      const std::vector<std::size_t> idx(order.begin() + b0,
                                         order.begin() + std::min(order.size(), b0 + options.batch));
      const Batch b = train_loader.Load(idx, info, options.augment, &rng, options.sigma);
      optimizer.zero_grad();
      torch::Tensor loss = torch::zeros({}, torch::kFloat32);
      for (const torch::Tensor& stack : net->forward(b.input)) loss = loss + MaskedMse(stack, b);
      loss.backward();
      optimizer.step();
      loss_sum += loss.item<double>() / info.shape.stacks;
      ++batches;
    }
    const Validation v = Validate(net, val_loader, validation, info, setup, options.batch);
    EpochReport r;
    r.epoch = epoch;
    r.train_loss = loss_sum / std::max(1, batches);
    r.val_loss = validation.examples.empty() ? r.train_loss : v.loss;
    r.val_pck = v.pck;
    r.val_rmse_px = v.rmse;
    r.learning_rate = state["lr"].get<double>();
    // Without validation examples the training loss stands in, and decides alone.
    const double pck = validation.examples.empty() ? 1.0 : r.val_pck;
    r.best =
        IsBetterEpoch(pck, r.val_loss, state.value("best_pck", -1.0), state.value("best_pck_loss", 1e300));
    if (r.best) {
      state["best_pck"] = pck;
      state["best_pck_loss"] = r.val_loss;
      pose2d::SaveModel(out / "model.pt", net, info);
    }
    if (r.val_loss < state["best_loss"].get<double>()) {
      state["best_loss"] = r.val_loss;
      state["stale"] = 0;
    } else if (state["stale"] = state["stale"].get<int>() + 1;
               state["stale"].get<int>() >= options.patience) {
      state["lr"] = state["lr"].get<double>() * 0.1;
      state["stale"] = 0;
      SetLearningRate(optimizer, state["lr"].get<double>());
    }
    state["epoch"] = epoch;
    pose2d::SaveModel(last, net, info);
    torch::save(optimizer, (out / "optimizer.pt").string() + ".tmp");
    fs::rename((out / "optimizer.pt").string() + ".tmp", out / "optimizer.pt");
    WriteTextFileAtomically(state_file, state.dump(2) + "\n");
    r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    const fs::path csv = out / "training.csv";
    const bool header = !fs::exists(csv);
    std::ofstream log(csv, std::ios::app);
    if (header) log << "epoch,train_loss,val_loss,val_pck50,val_rmse_px,learning_rate,seconds,best\n";
    log << fmt::format("{},{:.6g},{:.6g},{:.4f},{:.3f},{:.3g},{:.1f},{}\n", r.epoch, r.train_loss, r.val_loss,
                       r.val_pck, r.val_rmse_px, r.learning_rate, r.seconds, r.best ? 1 : 0);
    reports.push_back(r);
    if (report) report(r);
  }
  return reports;
}

}  // namespace df3d
