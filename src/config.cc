#include "config.h"

#include <fmt/format.h>

#include <filesystem>
#include <sstream>

#include "errors.h"

namespace armsim {

TableReader::TableReader(const toml::table* table, std::string file, std::string prefix)
    : table_(table), file_(std::move(file)), prefix_(std::move(prefix)) {}

std::string TableReader::field(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void TableReader::fail(const std::string& key, const std::string& what) const {
  throw InputError(fmt::format("{}: field '{}': {}", file_, field(key), what));
}

bool TableReader::has(const std::string& key) const { return table_ && table_->contains(key); }

const toml::node* TableReader::node(const std::string& key) const {
  read_.insert(key);
  return table_ ? table_->get(key) : nullptr;
}

double TableReader::number(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a number is required)");
  if (!n->is_number()) fail(key, "must be a number");
  return n->value<double>().value();
}

double TableReader::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : (read_.insert(key), fallback);
}

int TableReader::integer(const std::string& key, int fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_integer()) fail(key, "must be an integer");
  return static_cast<int>(n->value<int64_t>().value());
}

bool TableReader::boolean(const std::string& key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_boolean()) fail(key, "must be true or false");
  return n->value<bool>().value();
}

std::string TableReader::string(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a string is required)");
  if (!n->is_string()) fail(key, "must be a string");
  return n->value<std::string>().value();
}

std::string TableReader::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : (read_.insert(key), fallback);
}

Eigen::VectorXd TableReader::vector(const std::string& key, int size) const {
  const toml::node* n = node(key);
  if (!n) fail(key, fmt::format("missing (an array of {} numbers is required)", size));
  const toml::array* a = n->as_array();
  if (!a || static_cast<int>(a->size()) != size)
    fail(key, fmt::format("must be an array of {} numbers", size));
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    if (!(*a)[i].is_number()) fail(key, fmt::format("element {} must be a number", i));
    v[i] = (*a)[i].value<double>().value();
  }
  return v;
}

Eigen::VectorXd TableReader::vector(const std::string& key, const Eigen::VectorXd& fallback) const {
  return has(key) ? vector(key, static_cast<int>(fallback.size())) : (read_.insert(key), fallback);
}

TableReader TableReader::table(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a table is required)");
  if (!n->is_table()) fail(key, "must be a table");
  return TableReader(n->as_table(), file_, field(key));
}

std::optional<TableReader> TableReader::optional_table(const std::string& key) const {
  if (!has(key)) return (read_.insert(key), std::nullopt);
  return table(key);
}

std::vector<TableReader> TableReader::array_of_tables(const std::string& key) const {
  std::vector<TableReader> out;
  const toml::node* n = node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "must be an array of tables ([[" + field(key) + "]])");
  for (size_t i = 0; i < a->size(); ++i) {
    if (!(*a)[i].is_table()) fail(key, fmt::format("element {} must be a table", i));
    out.emplace_back((*a)[i].as_table(), file_, fmt::format("{}[{}]", field(key), i));
  }
  return out;
}

std::vector<std::string> TableReader::keys() const {
  std::vector<std::string> out;
  if (table_)
    for (const auto& [k, v] : *table_) out.emplace_back(k.str());
  return out;
}

void TableReader::reject_unknown_keys() const {
  for (const std::string& k : keys())
    if (!read_.count(k)) fail(k, "unknown key (check the spelling; see models/scenes/README.md)");
}

double require_positive(const TableReader& r, const std::string& key, double value) {
  if (!(value > 0)) r.fail(key, fmt::format("must be > 0 (got {})", value));
  return value;
}

double require_nonnegative(const TableReader& r, const std::string& key, double value) {
  if (!(value >= 0)) r.fail(key, fmt::format("must be >= 0 (got {})", value));
  return value;
}

toml::table parse_toml_file(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path + ": no such file");
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

}  // namespace armsim
