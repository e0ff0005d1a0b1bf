#include <armsim/config/config.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>

#include <armsim/core/errors.h>
#include <armsim/core/text.h>

namespace armsim {

TableReader::TableReader(const toml::table* table, std::string file, std::string prefix)
    : table_(table), file_(std::move(file)), prefix_(std::move(prefix)) {}

namespace {

// Values as JSON text (numbers are finite here: {} is their shortest exact form).
std::string json_text(double v) { return fmt::format("{}", v); }
std::string json_text(std::int64_t v) { return fmt::format("{}", v); }
std::string json_text(bool v) { return v ? "true" : "false"; }
std::string json_text(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += {'\\', c};
    else if (static_cast<unsigned char>(c) < 0x20) out += fmt::format("\\u{:04x}", static_cast<int>(c));
    else out += c;
  }
  return out + "\"";
}
std::string json_text(const Eigen::VectorXd& v) {
  std::string t = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) t += (i ? ", " : "") + json_text(v[i]);
  return t + "]";
}
std::string json_text(const Eigen::MatrixXd& m) {  // rows(): one array per row
  std::string t = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) t += (r ? ", " : "") + json_text(Eigen::VectorXd(m.row(r).transpose()));
  return t + "]";
}
std::string json_text(const std::vector<std::string>& v) {
  std::string t = "[";
  for (size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + json_text(v[i]);
  return t + "]";
}

}  // namespace

template <class T>
const T& TableReader::noted(const std::string& key, const T& value) const {
  if (log_) (*log_)[field(key)] = json_text(value);
  return value;
}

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

namespace {

// 2^53: the largest integer range a double holds without rounding.
constexpr std::int64_t kExactDoubleInteger = std::int64_t(1) << 53;

// A number node's value as a finite double, or a message saying why not.
std::optional<double> finite_number(const toml::node& n, std::string& why) {
  if (const auto* i = n.as_integer()) {
    const std::int64_t v = i->get();
    if (v > kExactDoubleInteger || v < -kExactDoubleInteger) {
      why = fmt::format("integer {} is too large to be held exactly (at most 2^53 in magnitude)", v);
      return std::nullopt;
    }
    return static_cast<double>(v);
  }
  if (const auto* f = n.as_floating_point()) {
    if (!std::isfinite(f->get())) {
      why = fmt::format("must be a finite number (got {})", f->get());
      return std::nullopt;
    }
    return f->get();
  }
  why = "must be a number";
  return std::nullopt;
}

}  // namespace

double TableReader::number(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a number is required)");
  std::string why;
  const std::optional<double> v = finite_number(*n, why);
  if (!v) fail(key, why);
  return noted(key, *v);
}

double TableReader::number(const std::string& key, double fallback) const {
  return has(key) ? number(key) : (read_.insert(key), noted(key, fallback));
}

double TableReader::number(const std::string& key, double fallback, const Range& range) const {
  if (has(key)) return range.check(*this, key, number(key));
  // A default out of range conflicts with another value the user set (a 2 s scene and the 5 s
  // default settling time): say it is the default, and which key to set.
  try {
    return range.check(*this, key, number(key, fallback));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}; {} is the default, as the file does not set '{}': set it", e.what(), fallback,
                                 field(key)));
  }
}

double TableReader::number(const std::string& key, const Range& range) const { return range.check(*this, key, number(key)); }

std::int64_t TableReader::integer(const std::string& key, std::int64_t fallback, std::int64_t min,
                                  std::int64_t max) const {
  const toml::node* n = node(key);
  if (!n) return noted(key, fallback);
  const auto* i = n->as_integer();
  if (!i) fail(key, fmt::format("must be an integer between {} and {}", min, max));
  if (i->get() < min || i->get() > max)
    fail(key, fmt::format("must be an integer between {} and {} (got {})", min, max, i->get()));
  return noted(key, i->get());
}

bool TableReader::boolean(const std::string& key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return noted(key, fallback);
  if (!n->is_boolean()) fail(key, "must be true or false");
  return noted(key, n->value<bool>().value());
}

std::string TableReader::string(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a string is required)");
  if (!n->is_string()) fail(key, "must be a string");
  const std::string& text = n->as_string()->get();
  if (text.find('\0') != std::string::npos) fail(key, "must not contain a NUL character");
  return noted(key, text);
}

std::string TableReader::string(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : (read_.insert(key), noted(key, fallback));
}

Eigen::VectorXd TableReader::vector(const std::string& key, int size) const {
  const toml::node* n = node(key);
  if (!n) fail(key, fmt::format("missing (an array of {} numbers is required)", size));
  const toml::array* a = n->as_array();
  if (!a || static_cast<int>(a->size()) != size)
    fail(key, fmt::format("must be an array of {} numbers", size));
  Eigen::VectorXd v(size);
  for (int i = 0; i < size; ++i) {
    std::string why;
    const std::optional<double> x = finite_number((*a)[i], why);
    if (!x) fail(key, fmt::format("element {}: {}", i, why));
    v[i] = *x;
  }
  return noted(key, v);
}

Eigen::VectorXd TableReader::vector(const std::string& key, const Eigen::VectorXd& fallback) const {
  return has(key) ? vector(key, static_cast<int>(fallback.size())) : (read_.insert(key), noted(key, fallback));
}

Eigen::VectorXd TableReader::vector(const std::string& key, const Eigen::VectorXd& fallback, const Range& range) const {
  const Eigen::VectorXd v = vector(key, fallback);
  for (Eigen::Index i = 0; i < v.size(); ++i) range.check(*this, key, v[i]);
  return v;
}

Eigen::MatrixXd TableReader::rows(const std::string& key, int size, int min_count, int max_count) const {
  const std::string shape = fmt::format("an array of {} to {} arrays of {} numbers", min_count, max_count, size);
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (" + shape + " is required)");
  const toml::array* a = n->as_array();
  if (!a) fail(key, "must be " + shape);
  const int count = static_cast<int>(a->size());
  if (count < min_count || count > max_count) fail(key, fmt::format("must be {} (got {})", shape, count));
  Eigen::MatrixXd m(count, size);
  for (int r = 0; r < count; ++r) {
    const toml::array* row = (*a)[r].as_array();
    if (!row || static_cast<int>(row->size()) != size)
      fail(key, fmt::format("element {} must be an array of {} numbers", r, size));
    for (int c = 0; c < size; ++c) {
      std::string why;
      const std::optional<double> x = finite_number((*row)[c], why);
      if (!x) fail(key, fmt::format("element {}[{}]: {}", r, c, why));
      m(r, c) = *x;
    }
  }
  return noted(key, m);
}

TableReader TableReader::table(const std::string& key) const {
  const toml::node* n = node(key);
  if (!n) fail(key, "missing (a table is required)");
  if (!n->is_table()) fail(key, "must be a table");
  TableReader sub(n->as_table(), file_, field(key));
  sub.log_ = log_;
  return sub;
}

std::optional<TableReader> TableReader::optional_table(const std::string& key) const {
  if (!has(key)) return (read_.insert(key), std::nullopt);
  return table(key);
}

std::vector<std::string> TableReader::strings(const std::string& key, const std::vector<std::string>& fallback) const {
  const toml::node* n = node(key);
  if (!n) return noted(key, fallback);
  const toml::array* a = n->as_array();
  if (!a) fail(key, "must be an array of strings");
  std::vector<std::string> out;
  for (size_t i = 0; i < a->size(); ++i) {
    const std::optional<std::string> v = (*a)[i].value<std::string>();
    if (!(*a)[i].is_string() || !v) fail(key, fmt::format("element {} must be a string", i));
    if (v->find('\0') != std::string::npos) fail(key, fmt::format("element {} holds a NUL character", i));
    out.push_back(*v);
  }
  return noted(key, out);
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
    out.back().log_ = log_;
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

namespace {
std::string upper_bound_text(double max) { return max == kUnbounded ? "" : fmt::format(" and <= {}", max); }
}  // namespace

double Range::check(const TableReader& r, const std::string& key, double value) const {
  switch (kind_) {
    case Kind::kPositive:
      if (!(value > 0 && value <= max_)) r.fail(key, fmt::format("must be > 0{} (got {})", upper_bound_text(max_), value));
      break;
    case Kind::kNonnegative:
      if (!(value >= 0 && value <= max_)) r.fail(key, fmt::format("must be >= 0{} (got {})", upper_bound_text(max_), value));
      break;
    case Kind::kBetween:
      if (!(value >= min_ && value <= max_)) r.fail(key, fmt::format("must be between {} and {} (got {})", min_, max_, value));
      break;
  }
  return value;
}

double require_positive(const TableReader& r, const std::string& key, double value, double max) {
  return Range::positive(max).check(r, key, value);
}

double require_nonnegative(const TableReader& r, const std::string& key, double value, double max) {
  return Range::nonnegative(max).check(r, key, value);
}

double require_between(const TableReader& r, const std::string& key, double value, double min, double max) {
  return Range::between(min, max).check(r, key, value);
}

void merge_tables(toml::table& into, const toml::table& from) {
  for (const auto& entry : from) {
    toml::node* existing = into.get(entry.first);
    if (existing && existing->is_table() && entry.second.is_table())
      merge_tables(*existing->as_table(), *entry.second.as_table());
    else
      into.insert_or_assign(entry.first, entry.second);
  }
}

namespace {

// One part of a dotted key: a bare or quoted name, then any [N] array indices.
struct KeyPart {
  std::string name;
  std::vector<size_t> indices;
};

// Parses a.b."c d"[0].e; throws std::invalid_argument saying what is wrong.
std::vector<KeyPart> parse_key(const std::string& key) {
  std::vector<KeyPart> parts;
  size_t i = 0;
  const auto bare = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; };
  while (true) {
    KeyPart part;
    if (i < key.size() && key[i] == '"') {
      for (++i; i < key.size() && key[i] != '"'; ++i) {
        if (key[i] == '\\' && i + 1 < key.size()) ++i;
        part.name += key[i];
      }
      if (i == key.size()) throw std::invalid_argument("an unterminated quoted part");
      ++i;
    } else {
      while (i < key.size() && bare(key[i])) part.name += key[i++];
      if (part.name.empty())
        throw std::invalid_argument(i < key.size() ? fmt::format("'{}' where a name should be", key[i]) : "an empty part");
    }
    while (i < key.size() && key[i] == '[') {
      const size_t close = key.find(']', i);
      const std::string digits = close == std::string::npos ? "" : key.substr(i + 1, close - i - 1);
      if (digits.empty() || digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), ::isdigit))
        throw std::invalid_argument("an index must be [N], N a whole number from 0");
      part.indices.push_back(std::stoul(digits));
      i = close + 1;
    }
    parts.push_back(std::move(part));
    if (i == key.size()) return parts;
    if (key[i] != '.') throw std::invalid_argument(fmt::format("'{}' after a part (parts are joined by '.')", key[i]));
    ++i;
  }
}

}  // namespace

void check_key(const std::string& key) {
  try {
    parse_key(key);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("not a key ({})", e.what()));
  }
}

void assign_key(toml::table& document, const std::string& key, const toml::node& value) {
  check_key(key);
  const std::vector<KeyPart> parts = parse_key(key);
  toml::table* table = &document;
  std::string where;
  for (size_t p = 0; p < parts.size(); ++p) {
    const KeyPart& part = parts[p];
    where += (where.empty() ? "" : ".") + part.name;
    const bool last = p + 1 == parts.size();
    if (last && part.indices.empty()) {
      toml::node* existing = table->get(part.name);
      if (existing && existing->is_table() && value.is_table())
        merge_tables(*existing->as_table(), *value.as_table());
      else
        table->insert_or_assign(part.name, value);
      return;
    }
    toml::node* node = table->get(part.name);
    if (!node && part.indices.empty()) node = &table->insert_or_assign(part.name, toml::table{}).first->second;
    if (!node) throw InputError(fmt::format("'{}' is not in the scene (an index needs an existing array)", where));
    for (size_t k = 0; k < part.indices.size(); ++k) {
      toml::array* array = node->as_array();
      if (!array) throw InputError(fmt::format("'{}' is not an array", where));
      if (part.indices[k] >= array->size())
        throw InputError(fmt::format("'{}' has {} entries, no [{}]", where, array->size(), part.indices[k]));
      where += fmt::format("[{}]", part.indices[k]);
      node = array->get(part.indices[k]);
      if (last && k + 1 == part.indices.size()) {
        if (node->is_table() && value.is_table())
          merge_tables(*node->as_table(), *value.as_table());
        else
          array->replace(array->cbegin() + static_cast<std::ptrdiff_t>(part.indices[k]), value);
        return;
      }
    }
    table = node->as_table();
    if (!table) throw InputError(fmt::format("'{}' is not a table", where));
  }
}

void apply_override(toml::table& document, const std::string& assignment, const std::string& option) {
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0)
    throw InputError(fmt::format("{} '{}': give KEY=VALUE (e.g. {} controllers.ctc.kp=20)", option, assignment, option));
  const std::string key = assignment.substr(0, equals), value = assignment.substr(equals + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    // Not a TOML value: a bare word, as a string (path.kind=circle).
    parsed.insert_or_assign("v", value);
  }
  try {
    assign_key(document, key, *parsed.get("v"));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} '{}': {}", option, assignment, e.what()));
  }
}

toml::table parse_toml_file(const std::string& path, std::string* bytes_read) {
  check_path_text(path, path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path + (std::filesystem::is_directory(path, ec) ? ": is a directory, not a TOML file" : ": no such file"));
  const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot read ({})", path, ec.message()));
  if (bytes > kMaxTomlFileBytes)
    throw InputError(fmt::format("{}: {} bytes, more than the {} a scene file may have", path, bytes, kMaxTomlFileBytes));
  std::string text = read_whole_file(path);
  try {
    toml::table table = toml::parse(text, path);
    if (bytes_read) *bytes_read = std::move(text);
    return table;
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

}  // namespace armsim
