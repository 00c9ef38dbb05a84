#include "df3d/io/points3d.h"

#include <array>
#include <cmath>
#include <set>

#include "df3d/io/csv.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

constexpr const char* kFields[] = {"x", "y", "z", "error", "ncams", "score"};

// Joint part of a column name "{joint}_{field}", or "" if it is not one.
std::string JointOfColumn(const std::string& column) {
  for (const char* field : kFields) {
    const std::string suffix = std::string("_") + field;
    if (column.size() > suffix.size() &&
        column.compare(column.size() - suffix.size(), suffix.size(), suffix) == 0) {
      return column.substr(0, column.size() - suffix.size());
    }
  }
  return "";
}

}  // namespace

Points3D Points3D::Unknown(int frames, int joints) {
  Points3D points;
  points.fnum.resize(frames);
  for (int f = 0; f < frames; ++f) points.fnum[f] = f;
  const double nan = std::nan("");
  for (auto* array : {&points.x, &points.y, &points.z, &points.error, &points.score}) {
    array->setConstant(frames, joints, nan);
  }
  points.ncams.setZero(frames, joints);
  return points;
}

void Points3D::SetPosition(int row, int joint, const Eigen::Vector3d& p) {
  x(row, joint) = p.x();
  y(row, joint) = p.y();
  z(row, joint) = p.z();
}

Points3D ReadPoints3D(const std::filesystem::path& path, const Skeleton& skeleton) {
  CsvReader csv(path);
  const int fnum_column = csv.RequireColumn("fnum");
  for (const auto& column : csv.header()) {
    const std::string joint = JointOfColumn(column);
    const bool anipose_extra = column.rfind("M_", 0) == 0 || column.rfind("center_", 0) == 0;
    if (!joint.empty() && !anipose_extra && skeleton.JointIndex(joint) < 0) {
      ThrowInputError("{}:1: column '{}' names unknown joint '{}' (skeleton '{}')", path.string(), column,
                      joint, skeleton.name());
    }
  }
  const int joints = skeleton.num_joints();
  std::vector<std::array<int, 6>> columns(joints);
  for (int j = 0; j < joints; ++j) {
    for (int field = 0; field < 6; ++field) {
      const std::string name = skeleton.joint_name(j) + "_" + kFields[field];
      columns[j][field] = field < 3 ? csv.RequireColumn(name) : csv.Column(name);
    }
  }

  std::vector<std::vector<double>> rows;
  std::vector<int> fnum;
  std::set<int> seen;
  while (csv.Next()) {
    const long long frame = csv.Int(fnum_column);
    if (frame < 0 || !seen.insert(static_cast<int>(frame)).second) {
      ThrowInputError("{}: fnum {} is negative or repeated", csv.Where(), frame);
    }
    fnum.push_back(static_cast<int>(frame));
    std::vector<double> row(static_cast<std::size_t>(joints) * 6, std::nan(""));
    for (int j = 0; j < joints; ++j) {
      for (int field = 0; field < 6; ++field) {
        if (columns[j][field] >= 0) row[j * 6 + field] = csv.Double(columns[j][field], true);
      }
    }
    rows.push_back(std::move(row));
  }

  Points3D points = Points3D::Unknown(static_cast<int>(rows.size()), joints);
  points.fnum = std::move(fnum);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (int j = 0; j < joints; ++j) {
      const double* v = &rows[r][j * 6];
      points.x(r, j) = v[0];
      points.y(r, j) = v[1];
      points.z(r, j) = v[2];
      points.error(r, j) = v[3];
      points.ncams(r, j) = std::isfinite(v[4]) ? static_cast<int>(std::lround(v[4])) : 0;
      points.score(r, j) = v[5];
    }
  }
  return points;
}

void WritePoints3D(const std::filesystem::path& path, const Points3D& points, const Skeleton& skeleton) {
  DF3D_CHECK(points.num_joints() == skeleton.num_joints());
  WriteFileAtomically(path, [&](std::ostream& out) {
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      for (const char* field : kFields) out << skeleton.joint_name(j) << '_' << field << ',';
    }
    out << "fnum\n";
    for (int r = 0; r < points.num_frames(); ++r) {
      for (int j = 0; j < skeleton.num_joints(); ++j) {
        out << FormatDouble(points.x(r, j)) << ',' << FormatDouble(points.y(r, j)) << ','
            << FormatDouble(points.z(r, j)) << ',' << FormatDouble(points.error(r, j)) << ','
            << points.ncams(r, j) << ',' << FormatDouble(points.score(r, j)) << ',';
      }
      out << points.fnum[r] << '\n';
    }
  });
}

}  // namespace df3d
