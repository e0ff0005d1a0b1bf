// Strict reading of TOML tables: every field is looked up by name, typed, range-checked, and any
// key nobody asked for is an error (a typo must not silently fall back to a default).
#pragma once

#include <toml++/toml.h>

#include <armsim/core/errors.h>

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace armsim {

// Every value a reader (and the readers of its sub-tables) handed out, by dotted field, as JSON
// text: the file's value or the default used in its place. summary.json's "parameters".
using ParameterLog = std::map<std::string, std::string>;

class TableReader;

constexpr double kUnbounded = std::numeric_limits<double>::max();

// The interval a number must lie in: (0, max], [0, max] or [min, max]. The upper bounds are the
// physical ranges documented in models/scenes/README.md.
class Range {
 public:
  static constexpr Range positive(double max = kUnbounded) { return {Kind::kPositive, 0, max}; }
  static constexpr Range nonnegative(double max = kUnbounded) { return {Kind::kNonnegative, 0, max}; }
  static constexpr Range between(double min, double max) { return {Kind::kBetween, min, max}; }
  // `value` if it lies in the range, else InputError naming the field ("must be > 0 and <= 10
  // (got 0)").
  double check(const TableReader& r, const std::string& key, double value) const;

 private:
  enum class Kind { kPositive, kNonnegative, kBetween };
  constexpr Range(Kind kind, double min, double max) : kind_(kind), min_(min), max_(max) {}
  Kind kind_;
  double min_, max_;
};

// An optional number key declared once: its name, the value of an absent key, its range. Where
// both its reader and a text about its default (a controller's summary) can see it.
struct NumberKey {
  const char* name;
  double fallback;
  Range range;
};

class TableReader {
 public:
  // `file` and `prefix` (dotted path of this table, "" at the top) are only used in messages.
  TableReader(const toml::table* table, std::string file, std::string prefix);

  bool has(const std::string& key) const;
  // Numbers are always finite (inf and nan are refused here, so no range check can miss them);
  // an integer is accepted as a number when a double holds it exactly (|i| <= 2^53).
  double number(const std::string& key) const;                  // required
  double number(const std::string& key, double fallback) const;  // optional
  double number(const std::string& key, double fallback, const Range& range) const;  // optional, in range
  double number(const std::string& key, const Range& range) const;                   // required, in range
  double number(const NumberKey& key) const { return number(key.name, key.fallback, key.range); }
  // Read as 64 bits and checked against [min, max]: never truncated to a smaller type.
  std::int64_t integer(const std::string& key, std::int64_t fallback, std::int64_t min, std::int64_t max) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string string(const std::string& key) const;  // never holds a NUL character
  std::string string(const std::string& key, const std::string& fallback) const;
  Eigen::VectorXd vector(const std::string& key, int size) const;  // required, exactly `size` finite numbers
  Eigen::VectorXd vector(const std::string& key, const Eigen::VectorXd& fallback) const;
  // Optional, each element in `range`.
  Eigen::VectorXd vector(const std::string& key, const Eigen::VectorXd& fallback, const Range& range) const;
  // Required array of min_count to max_count arrays of exactly `size` finite numbers each
  // (`waypoints = [[x, y, z], ...]`), one row of the result per element.
  Eigen::MatrixXd rows(const std::string& key, int size, int min_count, int max_count) const;
  TableReader table(const std::string& key) const;  // required sub-table
  std::optional<TableReader> optional_table(const std::string& key) const;
  std::vector<TableReader> array_of_tables(const std::string& key) const;  // [[key]] entries, may be empty
  // Optional array of strings (each without NUL); `fallback` when absent.
  std::vector<std::string> strings(const std::string& key, const std::vector<std::string>& fallback) const;
  // The key's TOML node as it is (nullptr when absent), marked as read: for values of any type.
  const toml::node* raw(const std::string& key) const { return node(key); }
  std::vector<std::string> keys() const;
  // Marks a key as known without reading it (a table shared by several readers).
  void ignore(const std::string& key) const { read_.insert(key); }
  // From now on, every typed value read (number ... strings, defaults included) is noted in
  // `log`, by this reader and by the readers of its sub-tables.
  void record_into(std::shared_ptr<ParameterLog> log) { log_ = std::move(log); }

  // Throws InputError for the first key of this table that was never asked for.
  void reject_unknown_keys() const;
  // Builds an InputError message "file: field 'prefix.key': what".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  std::string field(const std::string& key) const;
  const std::string& file() const { return file_; }

 private:
  const toml::node* node(const std::string& key) const;
  template <class T>
  const T& noted(const std::string& key, const T& value) const;
  const toml::table* table_;
  std::string file_, prefix_;
  mutable std::set<std::string> read_;
  std::shared_ptr<ParameterLog> log_;
};

// Range checks of a value already read, naming the field on failure: value in (0, max] or [0, max]
// (Range::positive(max).check(...), Range::nonnegative(max).check(...)).
double require_positive(const TableReader& r, const std::string& key, double value, double max = kUnbounded);
double require_nonnegative(const TableReader& r, const std::string& key, double value, double max = kUnbounded);
// value in [min, max].
double require_between(const TableReader& r, const std::string& key, double value, double min, double max);

// Largest scene (or other TOML) file armsim reads: scenes are a few kB; this refuses a wrong file
// before it costs memory and time.
constexpr std::uintmax_t kMaxTomlFileBytes = 4u << 20;
// Parses a TOML file; a syntax error, a missing, unreadable or oversized file becomes an
// InputError naming the file (and the line for syntax errors). `bytes_read`, if given, receives the
// file as read (one read serves the parse and, say, a hash of the file).
toml::table parse_toml_file(const std::string& path, std::string* bytes_read = nullptr);

// Applies `KEY=VALUE` to `document`: KEY a TOML key (dotted for nested tables, e.g.
// controllers.nmpc.weights_near; quoted parts allowed), VALUE a TOML value ("[300.0, 30.0]",
// "true", "\"circle\""; a bare word that is no TOML value is taken as a string). Tables on the way
// are created; tables merge, anything else replaces what was there. The result is read as
// strictly as the file itself. InputError naming `option` (e.g. "--set") for a malformed one.
// An array's entry is named by its index after the part: events[0].payload_kg.
void apply_override(toml::table& document, const std::string& assignment, const std::string& option);
// Sets KEY (as apply_override reads it) to `value` in `document`; InputError saying what is wrong
// with the key (without naming it: callers do).
void assign_key(toml::table& document, const std::string& key, const toml::node& value);
// InputError unless KEY is well formed (whatever the document holds).
void check_key(const std::string& key);
// Merges `from` into `into`: a table into a table key by key, anything else in place of what was
// (--set, and a controller variant's table over its controller's).
void merge_tables(toml::table& into, const toml::table& from);

}  // namespace armsim
