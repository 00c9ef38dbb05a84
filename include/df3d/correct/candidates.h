// Heatmap candidates as the pose2d stage stores them (df3d/pose2d/candidates.npy): float32
// (cameras, frames, joints, K, 3), for each heatmap its K strongest peaks (x, y, value) in image
// pixels, strongest first; NaN where the camera does not see the joint or past the last peak.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

#include "df3d/geometry/rig.h"
#include "df3d/geometry/skeleton.h"
#include "df3d/io/npy.h"
#include "df3d/io/points2d.h"

namespace df3d {

class CandidateArray {
 public:
  CandidateArray() = default;
  CandidateArray(int cameras, int frames, int joints, int peaks, std::vector<float> values);

  int cameras() const { return cameras_; }
  int frames() const { return frames_; }
  int joints() const { return joints_; }
  int peaks() const { return peaks_; }
  // The K peaks (x, y, value) of one heatmap; camera = index in the rig's order.
  const float* Peaks(int camera, int frame, int joint) const {
    return values_.data() + Offset(camera, frame, joint);
  }
  float* MutablePeaks(int camera, int frame, int joint) {
    return values_.data() + Offset(camera, frame, joint);
  }
  // Peaks before the first NaN one.
  int Count(int camera, int frame, int joint) const;

 private:
  std::size_t Offset(int camera, int frame, int joint) const {
    return ((static_cast<std::size_t>(camera) * frames_ + frame) * joints_ + joint) * peaks_ * 3;
  }
  int cameras_ = 0, frames_ = 0, joints_ = 0, peaks_ = 0;
  std::vector<float> values_;
};

// Where the correct stage reads candidates from, a block of frames at a time.
class CandidateSource {
 public:
  virtual ~CandidateSource() = default;
  virtual int frames() const = 0;
  // Frames [first, first + count), numbered from 0 in the result.
  virtual CandidateArray Read(int first, int count) const = 0;
};

// An array in memory as a source.
class CandidateArraySource : public CandidateSource {
 public:
  explicit CandidateArraySource(const CandidateArray& array) : array_(array) {}
  int frames() const override { return array_.frames(); }
  CandidateArray Read(int first, int count) const override;

 private:
  const CandidateArray& array_;
};

// candidates.npy read a block of frames at a time, so memory does not grow with the recording.
// The constructor throws InputError naming the file if the array is not float32 of 5 dimensions
// with one camera per rig camera, the skeleton's joints and 3 values per peak.
class CandidateFile : public CandidateSource {
 public:
  CandidateFile(std::filesystem::path path, const Rig& rig, const Skeleton& skeleton);
  int frames() const override { return frames_; }
  CandidateArray Read(int first, int count) const override;

 private:
  std::filesystem::path path_;
  NpyHeaderInfo header_;
  int cameras_ = 0, frames_ = 0, joints_ = 0, peaks_ = 0;
};

// The whole file in memory (same checks).
CandidateArray ReadCandidates(const std::filesystem::path& path, const Rig& rig, const Skeleton& skeleton);

// Throws InputError naming `origin` for an annotation of a frame outside [0, frames) or of a camera
// not in the rig.
void CheckAnnotations(std::span<const Detection2D> annotations, const Rig& rig, int frames,
                      const std::string& origin);

// Manual annotations: each annotated (frame, camera, joint) among the frames [first_frame,
// first_frame + candidates->frames()) becomes the only candidate of its heatmap, with value 1.
// Throws InputError as CheckAnnotations.
void ApplyAnnotations(std::span<const Detection2D> annotations, const Rig& rig, const std::string& origin,
                      CandidateArray* candidates, int first_frame = 0);

}  // namespace df3d
