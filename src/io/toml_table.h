// Typed, checked access to a parsed TOML table (private to the io module, so that only a few
// translation units parse toml++). Every error names the file, the key and what was expected.
#pragma once

#include <toml++/toml.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace df3d::io_internal {

// Parses TOML text; a syntax error becomes an InputError "ORIGIN:LINE:COLUMN: ...".
std::shared_ptr<const toml::table> ParseToml(std::string_view text, const std::string& origin);
std::shared_ptr<const toml::table> ParseTomlFile(const std::filesystem::path& path);

class TomlTable {
 public:
  TomlTable(std::shared_ptr<const toml::table> root, std::string origin);

  const std::string& origin() const { return origin_; }
  const toml::table& table() const { return *table_; }
  bool Has(std::string_view key) const;
  // Keys of this table, in file order.
  std::vector<std::string> Keys() const;
  // "FILE: key 'section.key'".
  std::string Where(std::string_view key) const;

  std::string String(std::string_view key) const;
  double Double(std::string_view key) const;
  long long Int(std::string_view key) const;
  bool Bool(std::string_view key) const;
  // A list of numbers; `size` >= 0 requires exactly that many.
  std::vector<double> Doubles(std::string_view key, int size = -1) const;
  std::vector<std::string> Strings(std::string_view key) const;
  // A rows x cols list of lists of numbers, row-major.
  std::vector<double> Matrix(std::string_view key, int rows, int cols) const;

  std::optional<TomlTable> OptionalTable(std::string_view key) const;
  TomlTable Table(std::string_view key) const;
  // An array of tables ([[name]] sections).
  std::vector<TomlTable> TableArray(std::string_view key) const;

 private:
  TomlTable(std::shared_ptr<const toml::table> root, const toml::table* table, std::string origin,
            std::string prefix);
  const toml::node& Require(std::string_view key, std::string_view expected) const;
  [[noreturn]] void Fail(std::string_view key, std::string_view expected) const;

  std::shared_ptr<const toml::table> root_;
  const toml::table* table_;
  std::string origin_;
  std::string prefix_;
};

}  // namespace df3d::io_internal
