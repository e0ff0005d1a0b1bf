#include <armsim/controllers/controller.h>

#include <fmt/format.h>

namespace armsim {

void add_per_joint(Diagnostics& list, const std::string& name, const std::string& unit, int count,
                   const std::function<double(int)>& value) {
  for (int i = 0; i < count; ++i) list.push_back({name + std::to_string(i + 1), unit, [value, i] { return value(i); }});
}

Diagnostic flag_diagnostic(std::string name, const bool& value) {
  return {std::move(name), "flag", [&value] { return value ? 1.0 : 0.0; }};
}

void read_diagnostics(const Diagnostics& list, std::vector<double>& values) {
  values.resize(list.size());
  for (size_t i = 0; i < list.size(); ++i) values[i] = list[i].value();
}

std::string number_text(double value) { return fmt::format("{}", value); }

std::string sample_rate_text(double sample_time_s) {
  return sample_time_s <= 1e-3 ? fmt::format("{} kHz", 1e-3 / sample_time_s) : fmt::format("{} Hz", 1 / sample_time_s);
}

}  // namespace armsim
