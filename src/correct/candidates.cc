#include "df3d/correct/candidates.h"

#include <cmath>

#include "df3d/io/npy.h"
#include "df3d/util/error.h"

namespace df3d {

CandidateArray::CandidateArray(int cameras, int frames, int joints, int peaks, std::vector<float> values)
    : cameras_(cameras), frames_(frames), joints_(joints), peaks_(peaks), values_(std::move(values)) {
  DF3D_CHECK(values_.size() == static_cast<std::size_t>(cameras) * frames * joints * peaks * 3);
}

int CandidateArray::Count(int camera, int frame, int joint) const {
  const float* p = Peaks(camera, frame, joint);
  int n = 0;
  while (n < peaks_ && std::isfinite(p[3 * n]) && std::isfinite(p[3 * n + 1]) && std::isfinite(p[3 * n + 2]))
    ++n;
  return n;
}

CandidateArray ReadCandidates(const std::filesystem::path& path, const Rig& rig, const Skeleton& skeleton) {
  const NpyArray array = ReadNpy(path);
  const auto& s = array.shape;
  if (s.size() != 5 || s[0] != static_cast<std::size_t>(rig.num_cameras()) ||
      s[2] != static_cast<std::size_t>(skeleton.num_joints()) || s[3] < 1 || s[4] != 3) {
    std::string shape;
    for (const std::size_t d : s) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    ThrowInputError("{}: shape ({}), expected (cameras = {}, frames, joints = {}, K, 3)", path.string(),
                    shape, rig.num_cameras(), skeleton.num_joints());
  }
  const float* data = array.data<float>();
  return CandidateArray(static_cast<int>(s[0]), static_cast<int>(s[1]), static_cast<int>(s[2]),
                        static_cast<int>(s[3]), std::vector<float>(data, data + array.size()));
}

void ApplyAnnotations(std::span<const Detection2D> annotations, const Rig& rig, const std::string& origin,
                      CandidateArray* candidates) {
  for (const Detection2D& a : annotations) {
    const int c = rig.CameraIndex(a.camera);
    if (c < 0 || a.frame < 0 || a.frame >= candidates->frames()) {
      ThrowInputError("{}: frame {}, camera {}: outside the candidates (frames 0..{}, the rig's cameras)",
                      origin, a.frame, a.camera, candidates->frames() - 1);
    }
    float* p = candidates->MutablePeaks(c, a.frame, a.joint);
    for (int i = 0; i < candidates->peaks() * 3; ++i) p[i] = std::nanf("");
    p[0] = static_cast<float>(a.x);
    p[1] = static_cast<float>(a.y);
    p[2] = 1.0f;
  }
}

}  // namespace df3d
