// What the libtorch that df3d was built against can do (torch-free header).
#pragma once

#include <string>

namespace df3d {

struct TorchInfo {
  std::string version;  // e.g. "1.13.1"
  bool cuda_available = false;
  int cuda_devices = 0;
  int threads = 0;  // intra-op threads libtorch uses now
};

TorchInfo GetTorchInfo();

}  // namespace df3d
