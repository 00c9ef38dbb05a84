// points2d.csv: one row per seen 2D detection, `frame,camera,joint,x,y,score`.
//
// x = column, y = row, pixels, origin at the centre of the top-left pixel. A joint that a camera
// does not see has no row. Extra columns (e.g. `visible` in synthetic truth) are allowed and
// ignored by the reader.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "df3d/geometry/rig.h"
#include "df3d/geometry/skeleton.h"

namespace df3d {

struct Detection2D {
  int frame = 0;
  int camera = 0;  // camera id
  int joint = 0;   // index in the skeleton
  double x = 0.0;
  double y = 0.0;
  double score = 0.0;
};

struct Points2DReadOptions {
  // If set, every camera id must be one of the rig's.
  const Rig* rig = nullptr;
};

// Throws InputError naming the file and line for: a missing column, a truncated row, a
// non-numeric or non-finite value, a negative frame, an unknown joint or camera, and the same
// (frame, camera, joint) twice.
std::vector<Detection2D> ReadPoints2D(const std::filesystem::path& path, const Skeleton& skeleton,
                                      const Points2DReadOptions& options = {});

// Writes rows sorted by (frame, camera, joint), atomically.
void WritePoints2D(const std::filesystem::path& path, std::vector<Detection2D> detections,
                   const Skeleton& skeleton);

// Writes points2d.csv a row at a time, for outputs too long to hold (rows in the caller's order,
// which should be (frame, camera, joint)). Nothing appears at `path` before Commit().
class Points2DStreamWriter {
 public:
  Points2DStreamWriter(const std::filesystem::path& path, const Skeleton& skeleton);
  ~Points2DStreamWriter();
  void Add(const Detection2D& detection);
  // Throws InputError naming the file if writing failed.
  void Commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace df3d
