// Strict reading of TOML tables: every field is looked up by name, typed, range-checked, and any
// key nobody asked for is an error (a typo must not silently fall back to a default).
#pragma once

#include <toml++/toml.h>

#include <Eigen/Core>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace armsim {

class TableReader {
 public:
  // `file` and `prefix` (dotted path of this table, "" at the top) are only used in messages.
  TableReader(const toml::table* table, std::string file, std::string prefix);

  bool has(const std::string& key) const;
  double number(const std::string& key) const;                  // required
  double number(const std::string& key, double fallback) const;  // optional
  int integer(const std::string& key, int fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;
  std::string string(const std::string& key, const std::string& fallback) const;
  Eigen::VectorXd vector(const std::string& key, int size) const;  // required, exactly `size` numbers
  Eigen::VectorXd vector(const std::string& key, const Eigen::VectorXd& fallback) const;
  TableReader table(const std::string& key) const;  // required sub-table
  std::optional<TableReader> optional_table(const std::string& key) const;
  std::vector<TableReader> array_of_tables(const std::string& key) const;  // [[key]] entries, may be empty
  std::vector<std::string> keys() const;
  // Marks a key as known without reading it (a table shared by several readers).
  void ignore(const std::string& key) const { read_.insert(key); }

  // Throws InputError for the first key of this table that was never asked for.
  void reject_unknown_keys() const;
  // Builds an InputError message "file: field 'prefix.key': what".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string field(const std::string& key) const;
  const std::string& file() const { return file_; }

 private:
  const toml::node* node(const std::string& key) const;
  const toml::table* table_;
  std::string file_, prefix_;
  mutable std::set<std::string> read_;
};

// Range checks that name the field on failure.
double require_positive(const TableReader& r, const std::string& key, double value);
double require_nonnegative(const TableReader& r, const std::string& key, double value);

// Parses a TOML file; a syntax error or a missing file becomes an InputError naming the file and line.
toml::table parse_toml_file(const std::string& path);

}  // namespace armsim
