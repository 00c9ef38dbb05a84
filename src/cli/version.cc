#include <fmt/core.h>

#include <Eigen/Core>
#include <opencv2/core/version.hpp>

#include "commands.h"
#include "df3d/util/version.h"
#ifdef DF3D_WITH_TORCH
#include "df3d/pose2d/torch_info.h"
#endif

namespace df3d::cli {

std::string VersionText() {
  std::string text = fmt::format("df3d {}\n  Eigen {}.{}.{}, OpenCV {}", Version(), EIGEN_WORLD_VERSION,
                                 EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, CV_VERSION);
#ifdef DF3D_WITH_TORCH
  const TorchInfo torch = GetTorchInfo();
  text += fmt::format(
      ", libtorch {} ({})", torch.version,
      torch.cuda_available ? fmt::format("CUDA, {} devices", torch.cuda_devices) : std::string("CPU only"));
#else
  text += ", without libtorch";
#endif
  return text;
}

}  // namespace df3d::cli
