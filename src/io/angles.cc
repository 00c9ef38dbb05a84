#include "df3d/io/angles.h"

#include <set>

#include "df3d/io/csv.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d {

Angles ReadAngles(const std::filesystem::path& path) {
  CsvReader csv(path);
  const int fnum_column = csv.RequireColumn("fnum");
  Angles angles;
  std::vector<int> angle_columns;
  std::set<std::string> names;
  for (int c = 0; c < static_cast<int>(csv.header().size()); ++c) {
    if (c == fnum_column) continue;
    const std::string& name = csv.header()[c];
    if (name.empty() || !names.insert(name).second) {
      ThrowInputError("{}:1: column {} ('{}') is empty or repeated", path.string(), c + 1, name);
    }
    angles.names.push_back(name);
    angle_columns.push_back(c);
  }
  std::vector<double> values;
  while (csv.Next()) {
    angles.fnum.push_back(static_cast<int>(csv.Int(fnum_column)));
    for (const int c : angle_columns) values.push_back(csv.Double(c, true));
  }
  const auto rows = static_cast<Eigen::Index>(angles.fnum.size());
  const auto cols = static_cast<Eigen::Index>(angle_columns.size());
  angles.values = Eigen::Map<Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), rows, cols);
  return angles;
}

void WriteAngles(const std::filesystem::path& path, const Angles& angles) {
  DF3D_CHECK(angles.values.rows() == static_cast<Eigen::Index>(angles.fnum.size()));
  DF3D_CHECK(angles.values.cols() == static_cast<Eigen::Index>(angles.names.size()));
  WriteFileAtomically(path, [&](std::ostream& out) {
    for (const auto& name : angles.names) out << name << ',';
    out << "fnum\n";
    for (Eigen::Index r = 0; r < angles.values.rows(); ++r) {
      for (Eigen::Index c = 0; c < angles.values.cols(); ++c) out << FormatDouble(angles.values(r, c)) << ',';
      out << angles.fnum[r] << '\n';
    }
  });
}

}  // namespace df3d
