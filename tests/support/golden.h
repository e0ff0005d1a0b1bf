// Golden checks that hold on any machine: numbers compared within a stated tolerance, never the
// bytes or the hash of a file made elsewhere (libm and CPU-dispatched kernels round differently
// from one machine to the next). tests/README.md lists every golden check, its tolerance and why.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace armsim::test {

// |a - b| <= relative * max(|a|, |b|) + absolute.
struct Tolerance {
  double relative = 0;
  double absolute = 0;
};
bool within(double a, double b, const Tolerance& t);

// Every number of `actual` against `reference`, which must have the same shape (keys, array
// sizes, strings, booleans and nulls equal). `tolerance` gets each number's JSON pointer; nullopt
// skips it (e.g. a wall time). One line per difference, naming the pointer and both values.
using ToleranceRule = std::function<std::optional<Tolerance>(const std::string& pointer)>;
std::vector<std::string> json_differences(const nlohmann::json& reference, const nlohmann::json& actual,
                                          const ToleranceRule& tolerance);

// A markdown table as comparison.md and the renders/ tables print it: the nearest heading above
// it, the header cells, and each row's cells (the first names the row).
struct MarkdownTable {
  std::string heading;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};
std::vector<MarkdownTable> markdown_tables(const std::string& text);

// A printed number ("0.3537", "1.173e+05", "41.1") and one unit of its last printed digit (what
// two printings of the same value to the same precision may differ by); nullopt if not a number.
struct PrintedNumber {
  double value, resolution;
};
std::optional<PrintedNumber> printed_number(const std::string& cell);

// The lines as one message (one a line), for a failed expectation.
std::string joined(const std::vector<std::string>& lines);

}  // namespace armsim::test
