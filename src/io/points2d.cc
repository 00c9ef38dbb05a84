#include "df3d/io/points2d.h"

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <unordered_map>

#include "df3d/io/csv.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d {

std::vector<Detection2D> ReadPoints2D(const std::filesystem::path& path, const Skeleton& skeleton,
                                      const Points2DReadOptions& options) {
  CsvReader csv(path);
  const int frame_column = csv.RequireColumn("frame");
  const int camera_column = csv.RequireColumn("camera");
  const int joint_column = csv.RequireColumn("joint");
  const int x_column = csv.RequireColumn("x");
  const int y_column = csv.RequireColumn("y");
  const int score_column = csv.RequireColumn("score");

  std::vector<Detection2D> detections;
  // (frame, camera, joint) packed into one key -> line where it was first given.
  std::unordered_map<std::uint64_t, int> first_line;
  while (csv.Next()) {
    Detection2D d;
    const long long frame = csv.Int(frame_column);
    if (frame < 0) ThrowInputError("{}: frame {} is negative", csv.Where(), frame);
    d.frame = static_cast<int>(frame);
    const long long camera = csv.Int(camera_column);
    if (camera < 0 || camera > 0xffff)
      ThrowInputError("{}: camera {} is not a camera id (0..65535)", csv.Where(), camera);
    d.camera = static_cast<int>(camera);
    if (options.rig != nullptr && options.rig->CameraIndex(d.camera) < 0) {
      ThrowInputError("{}: camera {} is not a camera of rig '{}'", csv.Where(), d.camera, options.rig->name);
    }
    d.joint = skeleton.JointIndex(csv.Field(joint_column));
    if (d.joint < 0) {
      ThrowInputError("{}: unknown joint '{}' (expected one of the {} joints of skeleton '{}', e.g. {})",
                      csv.Where(), csv.Field(joint_column), skeleton.num_joints(), skeleton.name(),
                      skeleton.joint_name(0));
    }
    d.x = csv.Double(x_column, false);
    d.y = csv.Double(y_column, false);
    d.score = csv.Double(score_column, false);
    const std::uint64_t key = (static_cast<std::uint64_t>(d.frame) << 32) |
                              (static_cast<std::uint64_t>(d.camera & 0xffff) << 16) |
                              static_cast<std::uint64_t>(d.joint);
    const auto [it, inserted] = first_line.emplace(key, csv.line());
    if (!inserted) {
      ThrowInputError("{}: frame {}, camera {}, joint {} was already given on line {}", csv.Where(), d.frame,
                      d.camera, skeleton.joint_name(d.joint), it->second);
    }
    detections.push_back(d);
  }
  return detections;
}

void WritePoints2D(const std::filesystem::path& path, std::vector<Detection2D> detections,
                   const Skeleton& skeleton) {
  std::sort(detections.begin(), detections.end(), [](const Detection2D& a, const Detection2D& b) {
    return std::tie(a.frame, a.camera, a.joint) < std::tie(b.frame, b.camera, b.joint);
  });
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "frame,camera,joint,x,y,score\n";
    for (const auto& d : detections) {
      out << d.frame << ',' << d.camera << ',' << skeleton.joint_name(d.joint) << ',' << FormatDouble(d.x)
          << ',' << FormatDouble(d.y) << ',' << FormatDouble(d.score) << '\n';
    }
  });
}

struct Points2DStreamWriter::Impl {
  Impl(const std::filesystem::path& path, const Skeleton& s) : file(path), skeleton(s) {}
  AtomicFile file;
  const Skeleton& skeleton;
};

Points2DStreamWriter::Points2DStreamWriter(const std::filesystem::path& path, const Skeleton& skeleton)
    : impl_(std::make_unique<Impl>(path, skeleton)) {
  impl_->file.stream() << "frame,camera,joint,x,y,score\n";
}

Points2DStreamWriter::~Points2DStreamWriter() = default;

void Points2DStreamWriter::Add(const Detection2D& d) {
  impl_->file.stream() << d.frame << ',' << d.camera << ',' << impl_->skeleton.joint_name(d.joint) << ','
                       << FormatDouble(d.x) << ',' << FormatDouble(d.y) << ',' << FormatDouble(d.score)
                       << '\n';
}

void Points2DStreamWriter::Commit() { impl_->file.Commit(); }

}  // namespace df3d
