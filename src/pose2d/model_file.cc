// Model files: a torch.save'd dict of plain values and tensors (see tools/convert_checkpoint.py),
// read and written with libtorch's pickler, so Python reads df3d's models and df3d reads Python's.
#include <torch/serialize.h>

#include <fstream>
#include <iterator>
#include <map>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "hourglass.h"

namespace df3d::pose2d {
namespace {

constexpr const char* kFormat = "df3d-hourglass";
constexpr int kVersion = 1;

int64_t IntField(const c10::impl::GenericDict& dict, const std::string& key, const std::string& origin) {
  const auto it = dict.find(key);
  if (it == dict.end() || !it->value().isInt()) ThrowInputError("{}: no integer '{}'", origin, key);
  return it->value().toInt();
}

int SmallPositive(const c10::impl::GenericDict& dict, const std::string& key, int max,
                  const std::string& origin) {
  const int64_t v = IntField(dict, key, origin);
  if (v < 1 || v > max) ThrowInputError("{}: '{}' = {} (expected 1 to {})", origin, key, v, max);
  return static_cast<int>(v);
}

}  // namespace

HourglassNet LoadModel(const std::filesystem::path& path, ModelInfo* info) {
  const std::string origin = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowInputError("{}: cannot open the model file", origin);
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  c10::IValue value;
  try {
    value = torch::pickle_load(bytes);
  } catch (const std::exception& e) {
    ThrowInputError(
        "{}: not a df3d model file ({} bytes; a PyTorch checkpoint must first be converted with "
        "tools/convert_checkpoint.py): {}",
        origin, bytes.size(), std::string(e.what()).substr(0, 200));
  }
  if (!value.isGenericDict()) ThrowInputError("{}: not a df3d model file (no dict at the top)", origin);
  const c10::impl::GenericDict dict = value.toGenericDict();
  const auto format = dict.find(std::string("format"));
  if (format == dict.end() || !format->value().isString() || format->value().toStringRef() != kFormat) {
    ThrowInputError("{}: not a df3d model file (format is not '{}')", origin, kFormat);
  }
  if (IntField(dict, "version", origin) != kVersion) {
    ThrowInputError("{}: model file version {} (this df3d reads {})", origin,
                    IntField(dict, "version", origin), kVersion);
  }
  ModelInfo result;
  result.shape.stacks = SmallPositive(dict, "stacks", 16, origin);
  result.shape.blocks = SmallPositive(dict, "blocks", 16, origin);
  result.shape.features = SmallPositive(dict, "features", 4096, origin);
  result.shape.inplanes = SmallPositive(dict, "inplanes", 4096, origin);
  result.shape.joints = SmallPositive(dict, "joints", 1024, origin);
  if (const auto it = dict.find(std::string("name")); it != dict.end() && it->value().isString()) {
    result.name = it->value().toStringRef();
  }
  if (const auto it = dict.find(std::string("input_mean")); it != dict.end() && it->value().isDouble()) {
    result.input_mean = it->value().toDouble();
  }
  if (dict.contains(std::string("input_width"))) {
    result.input_width = SmallPositive(dict, "input_width", 8192, origin);
    result.input_height = SmallPositive(dict, "input_height", 8192, origin);
    if (result.input_width % 64 != 0 || result.input_height % 64 != 0) {
      ThrowInputError("{}: input size {}x{} is not a multiple of 64", origin, result.input_width,
                      result.input_height);
    }
  }
  const auto state_it = dict.find(std::string("state"));
  if (state_it == dict.end() || !state_it->value().isGenericDict()) {
    ThrowInputError("{}: no 'state' dict of tensors", origin);
  }
  std::map<std::string, torch::Tensor> state;
  for (const auto& entry : state_it->value().toGenericDict()) {
    if (!entry.key().isString() || !entry.value().isTensor()) {
      ThrowInputError("{}: 'state' holds something other than named tensors", origin);
    }
    state.emplace(entry.key().toStringRef(), entry.value().toTensor());
  }

  HourglassNet net(result.shape);
  torch::NoGradGuard no_grad;
  auto copy = [&](const std::string& name, torch::Tensor& target) {
    const auto it = state.find(name);
    if (it == state.end()) ThrowInputError("{}: no tensor '{}' (the network has it)", origin, name);
    if (it->second.sizes() != target.sizes()) {
      ThrowInputError("{}: tensor '{}' has shape {} (expected {})", origin, name,
                      c10::str(it->second.sizes()), c10::str(target.sizes()));
    }
    target.copy_(it->second.to(target.dtype()));
    state.erase(it);
  };
  for (auto& p : net->named_parameters(true)) copy(p.key(), p.value());
  for (auto& b : net->named_buffers(true)) {
    if (b.key().ends_with("num_batches_tracked") && !state.contains(b.key())) continue;
    copy(b.key(), b.value());
  }
  if (!state.empty()) {
    ThrowInputError("{}: tensor '{}' is not part of a {}-stack, {}-block network", origin,
                    state.begin()->first, result.shape.stacks, result.shape.blocks);
  }
  if (info != nullptr) *info = result;
  return net;
}

void SaveModel(const std::filesystem::path& path, HourglassNet& net, const ModelInfo& info) {
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  dict.insert(std::string("format"), std::string(kFormat));
  dict.insert(std::string("version"), int64_t{kVersion});
  dict.insert(std::string("name"), info.name);
  dict.insert(std::string("stacks"), int64_t{info.shape.stacks});
  dict.insert(std::string("blocks"), int64_t{info.shape.blocks});
  dict.insert(std::string("features"), int64_t{info.shape.features});
  dict.insert(std::string("inplanes"), int64_t{info.shape.inplanes});
  dict.insert(std::string("joints"), int64_t{info.shape.joints});
  dict.insert(std::string("input_mean"), info.input_mean);
  dict.insert(std::string("input_width"), int64_t{info.input_width});
  dict.insert(std::string("input_height"), int64_t{info.input_height});
  c10::Dict<std::string, torch::Tensor> state;
  for (const auto& p : net->named_parameters(true))
    state.insert(p.key(), p.value().detach().cpu().contiguous());
  for (const auto& b : net->named_buffers(true)) state.insert(b.key(), b.value().detach().cpu().contiguous());
  dict.insert(std::string("state"), state);
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  WriteFileAtomically(
      path, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

}  // namespace df3d::pose2d
