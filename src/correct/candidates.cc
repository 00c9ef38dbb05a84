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

namespace {

void CheckShape(const std::filesystem::path& path, const std::vector<std::size_t>& s,
                const std::string& descr, const Rig& rig, const Skeleton& skeleton) {
  if (s.size() != 5 || s[0] != static_cast<std::size_t>(rig.num_cameras()) ||
      s[2] != static_cast<std::size_t>(skeleton.num_joints()) || s[3] < 1 || s[4] != 3) {
    std::string shape;
    for (const std::size_t d : s) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    ThrowInputError("{}: shape ({}), expected (cameras = {}, frames, joints = {}, K, 3)", path.string(),
                    shape, rig.num_cameras(), skeleton.num_joints());
  }
  if (descr != "<f4") ThrowInputError("{}: dtype '{}', expected float32 ('<f4')", path.string(), descr);
}

}  // namespace

CandidateArray CandidateArraySource::Read(int first, int count) const {
  DF3D_CHECK(first >= 0 && count >= 0 && first + count <= array_.frames());
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>(array_.cameras()) * count * array_.joints() * array_.peaks() * 3);
  const std::size_t frame_values = static_cast<std::size_t>(array_.joints()) * array_.peaks() * 3;
  for (int c = 0; c < array_.cameras(); ++c) {
    const float* begin = array_.Peaks(c, first, 0);
    values.insert(values.end(), begin, begin + frame_values * count);
  }
  return CandidateArray(array_.cameras(), count, array_.joints(), array_.peaks(), std::move(values));
}

CandidateFile::CandidateFile(std::filesystem::path path, const Rig& rig, const Skeleton& skeleton)
    : path_(std::move(path)), header_(ReadNpyHeader(path_)) {
  CheckShape(path_, header_.shape, header_.descr, rig, skeleton);
  cameras_ = static_cast<int>(header_.shape[0]);
  frames_ = static_cast<int>(header_.shape[1]);
  joints_ = static_cast<int>(header_.shape[2]);
  peaks_ = static_cast<int>(header_.shape[3]);
}

CandidateArray CandidateFile::Read(int first, int count) const {
  DF3D_CHECK(first >= 0 && count >= 0 && first + count <= frames_);
  const std::size_t frame_values = static_cast<std::size_t>(joints_) * peaks_ * 3;
  std::vector<float> values(cameras_ * frame_values * count);
  for (int c = 0; c < cameras_; ++c) {
    const std::size_t offset = (static_cast<std::size_t>(c) * frames_ + first) * frame_values * sizeof(float);
    ReadNpyData(path_, header_, offset, frame_values * count * sizeof(float),
                values.data() + c * frame_values * count);
  }
  return CandidateArray(cameras_, count, joints_, peaks_, std::move(values));
}

CandidateArray ReadCandidates(const std::filesystem::path& path, const Rig& rig, const Skeleton& skeleton) {
  const CandidateFile file(path, rig, skeleton);
  return file.Read(0, file.frames());
}

void CheckAnnotations(std::span<const Detection2D> annotations, const Rig& rig, int frames,
                      const std::string& origin) {
  for (const Detection2D& a : annotations) {
    if (rig.CameraIndex(a.camera) < 0 || a.frame < 0 || a.frame >= frames) {
      ThrowInputError("{}: frame {}, camera {}: outside the candidates (frames 0..{}, the rig's cameras)",
                      origin, a.frame, a.camera, frames - 1);
    }
  }
}

void ApplyAnnotations(std::span<const Detection2D> annotations, const Rig& rig, const std::string& origin,
                      CandidateArray* candidates, int first_frame) {
  for (const Detection2D& a : annotations) {
    const int c = rig.CameraIndex(a.camera);
    if (c < 0 || a.frame < 0) CheckAnnotations({&a, 1}, rig, first_frame + candidates->frames(), origin);
    const int frame = a.frame - first_frame;
    if (frame < 0 || frame >= candidates->frames()) continue;
    float* p = candidates->MutablePeaks(c, frame, a.joint);
    for (int i = 0; i < candidates->peaks() * 3; ++i) p[i] = std::nanf("");
    p[0] = static_cast<float>(a.x);
    p[1] = static_cast<float>(a.y);
    p[2] = 1.0f;
  }
}

}  // namespace df3d
