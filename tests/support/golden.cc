#include "golden.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace armsim::test {

bool within(double a, double b, const Tolerance& t) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= t.relative * std::max(std::abs(a), std::abs(b)) + t.absolute;
}

namespace {

void compare(const nlohmann::json& ref, const nlohmann::json& act, const std::string& pointer,
             const ToleranceRule& tolerance, std::vector<std::string>& out) {
  if (ref.is_number() && act.is_number()) {
    const auto t = tolerance(pointer);
    const double a = ref.get<double>(), b = act.get<double>();
    if (t && !within(a, b, *t))
      out.push_back(fmt::format("{}: {:.17g} against {:.17g} (relative {:.3g}; allowed {:g} relative + {:g})", pointer,
                                b, a, std::abs(a - b) / std::max(std::abs(a), std::abs(b)), t->relative,
                                t->absolute));
    return;
  }
  if (ref.type() != act.type()) {
    out.push_back(fmt::format("{}: {} against {}", pointer, act.dump(), ref.dump()));
    return;
  }
  if (ref.is_object()) {
    for (const auto& [key, value] : ref.items()) {
      if (!act.contains(key))
        out.push_back(fmt::format("{}/{}: missing", pointer, key));
      else
        compare(value, act[key], pointer + "/" + key, tolerance, out);
    }
    for (const auto& [key, value] : act.items())
      if (!ref.contains(key)) out.push_back(fmt::format("{}/{}: not in the reference", pointer, key));
  } else if (ref.is_array()) {
    if (ref.size() != act.size()) {
      out.push_back(fmt::format("{}: {} entries against {}", pointer, act.size(), ref.size()));
      return;
    }
    for (size_t i = 0; i < ref.size(); ++i) compare(ref[i], act[i], pointer + "/" + std::to_string(i), tolerance, out);
  } else if (ref != act) {
    out.push_back(fmt::format("{}: {} against {}", pointer, act.dump(), ref.dump()));
  }
}

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line.substr(1));  // after the leading '|'
  while (std::getline(in, cell, '|')) {
    const auto first = cell.find_first_not_of(' '), last = cell.find_last_not_of(' ');
    cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
  }
  return cells;
}

}  // namespace

std::vector<std::string> json_differences(const nlohmann::json& reference, const nlohmann::json& actual,
                                          const ToleranceRule& tolerance) {
  std::vector<std::string> out;
  compare(reference, actual, "", tolerance, out);
  return out;
}

std::vector<MarkdownTable> markdown_tables(const std::string& text) {
  std::vector<MarkdownTable> tables;
  std::istringstream in(text);
  std::string line, heading;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) heading = line.substr(line.find_first_not_of("# "));
    if (line.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    if (!in_table) {
      tables.push_back({heading, cells_of(line), {}});
      in_table = true;
    } else if (line.rfind("|---", 0) != 0) {
      tables.back().rows.push_back(cells_of(line));
    }
  }
  return tables;
}

std::optional<PrintedNumber> printed_number(const std::string& cell) {
  if (cell.empty()) return std::nullopt;
  char* end = nullptr;
  const double value = std::strtod(cell.c_str(), &end);
  if (end != cell.c_str() + cell.size()) return std::nullopt;
  // The last printed digit: digits after the point, less the exponent.
  const auto e = cell.find_first_of("eE");
  const std::string mantissa = cell.substr(0, e);
  const auto point = mantissa.find('.');
  const int decimals = point == std::string::npos ? 0 : static_cast<int>(mantissa.size() - point - 1);
  const int exponent = e == std::string::npos ? 0 : std::atoi(cell.c_str() + e + 1);
  return PrintedNumber{value, std::pow(10.0, exponent - decimals)};
}

std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

}  // namespace armsim::test
