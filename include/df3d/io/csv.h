// Reading CSV tables with errors that name the file, line and column.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace df3d {

// Reads a whole comma-separated file with a header line. Fields may be double-quoted; blank
// lines are skipped; "\r\n" line ends are accepted.
class CsvReader {
 public:
  // Throws InputError if the file cannot be read or has no header.
  explicit CsvReader(const std::filesystem::path& path);

  const std::filesystem::path& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  // Index of column `name`, or -1.
  int Column(std::string_view name) const;
  // Index of column `name`; throws InputError naming the file and the header if absent.
  int RequireColumn(std::string_view name) const;

  // Moves to the next row; false at the end. Throws InputError if the row's number of fields
  // differs from the header's (a truncated file, a stray comma).
  bool Next();
  // 1-based line number of the current row in the file.
  int line() const { return line_; }
  std::string_view Field(int column) const { return fields_.at(column); }
  // The field as a number; InputError naming file, line and column unless it is one.
  long long Int(int column) const;
  // NaN is accepted (empty, "nan", "NaN") only when `allow_missing`.
  double Double(int column, bool allow_missing) const;
  // "FILE:LINE".
  std::string Where() const;

 private:
  bool SplitLine(std::string_view line, std::vector<std::string>* fields) const;

  std::filesystem::path path_;
  std::string text_;
  std::size_t position_ = 0;
  int next_line_ = 1;
  int line_ = 0;
  std::vector<std::string> header_;
  std::vector<std::string> fields_;
};

// Formats a double for a CSV or TOML file: the shortest text that reads back exactly; "NaN" for
// a missing value.
std::string FormatDouble(double value);

// A text as one CSV field: double-quoted (quotes doubled) when it holds a comma or a quote, as
// CsvReader reads it back (a field cannot hold a line break).
std::string CsvField(const std::string& text);

}  // namespace df3d
