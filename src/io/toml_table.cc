#include "toml_table.h"

#include <cmath>

#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d::io_internal {

std::shared_ptr<const toml::table> ParseToml(std::string_view text, const std::string& origin) {
  try {
    return std::make_shared<const toml::table>(toml::parse(text, origin));
  } catch (const toml::parse_error& error) {
    ThrowInputError("{}:{}:{}: invalid TOML: {}", origin, error.source().begin.line,
                    error.source().begin.column, error.description());
  }
}

std::shared_ptr<const toml::table> ParseTomlFile(const std::filesystem::path& path) {
  return ParseToml(ReadTextFile(path), path.string());
}

TomlTable::TomlTable(std::shared_ptr<const toml::table> root, std::string origin)
    : TomlTable(root, root.get(), std::move(origin), "") {}

TomlTable::TomlTable(std::shared_ptr<const toml::table> root, const toml::table* table, std::string origin,
                     std::string prefix)
    : root_(std::move(root)), table_(table), origin_(std::move(origin)), prefix_(std::move(prefix)) {}

bool TomlTable::Has(std::string_view key) const { return table_->contains(key); }

std::vector<std::string> TomlTable::Keys() const {
  std::vector<std::string> keys;
  for (const auto& [key, node] : *table_) keys.emplace_back(key.str());
  return keys;
}

std::string TomlTable::Where(std::string_view key) const {
  return fmt::format("{}: key '{}{}'", origin_, prefix_, key);
}

void TomlTable::Fail(std::string_view key, std::string_view expected) const {
  throw InputError(fmt::format("{}: expected {}", Where(key), expected));
}

const toml::node& TomlTable::Require(std::string_view key, std::string_view expected) const {
  const toml::node* node = table_->get(key);
  if (node == nullptr) {
    throw InputError(fmt::format("{} is missing (expected {})", Where(key), expected));
  }
  return *node;
}

std::string TomlTable::String(std::string_view key) const {
  const toml::node& node = Require(key, "a string");
  if (!node.is_string()) Fail(key, "a string");
  return *node.value<std::string>();
}

double TomlTable::Double(std::string_view key) const {
  const toml::node& node = Require(key, "a number");
  if (!node.is_number()) Fail(key, "a number");
  return *node.value<double>();
}

long long TomlTable::Int(std::string_view key) const {
  const toml::node& node = Require(key, "an integer");
  if (!node.is_integer()) Fail(key, "an integer");
  return *node.value<long long>();
}

bool TomlTable::Bool(std::string_view key) const {
  const toml::node& node = Require(key, "true or false");
  if (!node.is_boolean()) Fail(key, "true or false");
  return *node.value<bool>();
}

std::vector<double> TomlTable::Doubles(std::string_view key, int size) const {
  const std::string expected =
      size >= 0 ? fmt::format("a list of {} numbers", size) : std::string("a list of numbers");
  const toml::array* array = Require(key, expected).as_array();
  if (array == nullptr || (size >= 0 && static_cast<int>(array->size()) != size)) Fail(key, expected);
  std::vector<double> values;
  for (const auto& element : *array) {
    if (!element.is_number()) Fail(key, expected);
    values.push_back(*element.value<double>());
  }
  return values;
}

std::vector<std::string> TomlTable::Strings(std::string_view key) const {
  const toml::array* array = Require(key, "a list of strings").as_array();
  if (array == nullptr) Fail(key, "a list of strings");
  std::vector<std::string> values;
  for (const auto& element : *array) {
    if (!element.is_string()) Fail(key, "a list of strings");
    values.push_back(*element.value<std::string>());
  }
  return values;
}

std::vector<double> TomlTable::Matrix(std::string_view key, int rows, int cols) const {
  const std::string expected =
      fmt::format("a {}x{} matrix (a list of {} lists of {} numbers)", rows, cols, rows, cols);
  const toml::array* array = Require(key, expected).as_array();
  if (array == nullptr || static_cast<int>(array->size()) != rows) Fail(key, expected);
  std::vector<double> values;
  for (const auto& row : *array) {
    const toml::array* row_array = row.as_array();
    if (row_array == nullptr || static_cast<int>(row_array->size()) != cols) Fail(key, expected);
    for (const auto& element : *row_array) {
      if (!element.is_number()) Fail(key, expected);
      values.push_back(*element.value<double>());
    }
  }
  return values;
}

std::optional<TomlTable> TomlTable::OptionalTable(std::string_view key) const {
  const toml::node* node = table_->get(key);
  if (node == nullptr) return std::nullopt;
  if (!node->is_table()) Fail(key, "a table");
  return TomlTable(root_, node->as_table(), origin_, fmt::format("{}{}.", prefix_, key));
}

TomlTable TomlTable::Table(std::string_view key) const {
  auto table = OptionalTable(key);
  if (!table) throw InputError(fmt::format("{} is missing (expected a table [{}])", Where(key), key));
  return *table;
}

std::vector<TomlTable> TomlTable::TableArray(std::string_view key) const {
  const std::string expected = fmt::format("an array of tables ([[{}]] sections)", key);
  const toml::array* array = Require(key, expected).as_array();
  if (array == nullptr) Fail(key, expected);
  std::vector<TomlTable> tables;
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::table* table = (*array)[i].as_table();
    if (table == nullptr) Fail(key, expected);
    tables.push_back(TomlTable(root_, table, origin_, fmt::format("{}{}[{}].", prefix_, key, i)));
  }
  return tables;
}

}  // namespace df3d::io_internal
