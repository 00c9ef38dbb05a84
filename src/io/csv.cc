#include "df3d/io/csv.h"

#include <cmath>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/parse.h"

namespace df3d {

CsvReader::CsvReader(const std::filesystem::path& path) : path_(path), text_(ReadTextFile(path)) {
  if (!Next()) ThrowInputError("{}: empty file (expected a header line)", path_.string());
  header_ = std::move(fields_);
  fields_.clear();
  for (auto& name : header_) name = std::string(Trim(name));
}

int CsvReader::Column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int CsvReader::RequireColumn(std::string_view name) const {
  const int column = Column(name);
  if (column < 0) {
    std::string header;
    for (const auto& h : header_) header += (header.empty() ? "" : ",") + h;
    ThrowInputError("{}:1: no column '{}' in the header (header is '{}')", path_.string(), name, header);
  }
  return column;
}

bool CsvReader::SplitLine(std::string_view line, std::vector<std::string>* fields) const {
  fields->clear();
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields->push_back(std::move(field));
      field.clear();
    } else {
      field += c;
    }
  }
  fields->push_back(std::move(field));
  return !quoted;
}

bool CsvReader::Next() {
  while (position_ < text_.size()) {
    std::size_t end = text_.find('\n', position_);
    if (end == std::string::npos) end = text_.size();
    std::string_view line(text_.data() + position_, end - position_);
    position_ = end + 1;
    line_ = next_line_++;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (Trim(line).empty()) continue;
    if (!SplitLine(line, &fields_)) ThrowInputError("{}: unterminated quoted field", Where());
    if (!header_.empty() && fields_.size() != header_.size()) {
      ThrowInputError("{}: {} fields, but the header has {} (truncated or malformed line)", Where(),
                      fields_.size(), header_.size());
    }
    return true;
  }
  return false;
}

long long CsvReader::Int(int column) const {
  const auto value = ParseInt(Field(column));
  if (!value) {
    ThrowInputError("{}: column '{}' is '{}', expected an integer", Where(), header_.at(column),
                    Field(column));
  }
  return *value;
}

double CsvReader::Double(int column, bool allow_missing) const {
  const auto value = ParseDouble(Field(column));
  if (!value && !(allow_missing && IsMissingValue(Field(column)))) {
    ThrowInputError("{}: column '{}' is '{}', expected a number", Where(), header_.at(column), Field(column));
  }
  const double result = value ? *value : std::nan("");
  if (!allow_missing && !std::isfinite(result)) {
    ThrowInputError("{}: column '{}' is '{}', expected a finite number", Where(), header_.at(column),
                    Field(column));
  }
  return result;
}

std::string CsvReader::Where() const { return fmt::format("{}:{}", path_.string(), line_); }

std::string FormatDouble(double value) {
  if (std::isnan(value)) return "NaN";
  return fmt::format("{}", value);
}

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

}  // namespace df3d
