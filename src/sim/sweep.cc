#include <armsim/sim/sweep.h>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>

#include <armsim/config/config.h>
#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/sim/simulation.h>

namespace armsim {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxCases = 1000000;

// The shortest text that reads back to the same double, always a TOML float ("5.0", not "5").
std::string float_text(double v) {
  std::string t = fmt::format("{}", v);
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
  return t;
}

// Point k of `count` evenly spaced from lo to hi, as the shortest decimal within 2 ulps of the
// arithmetic's result: 0.8 + 0.4 * 3 / 4 is 1.1000000000000001 in doubles, and the user meant 1.1.
double grid_point(double lo, double hi, int k, int count) {
  if (count == 1 || k == 0) return lo;
  if (k == count - 1) return hi;
  const double exact = lo + (hi - lo) * k / (count - 1);
  const double magnitude = std::abs(exact);
  const double tolerance = 2 * (std::nextafter(magnitude, std::numeric_limits<double>::infinity()) - magnitude);  // 2 ulps
  for (int digits = 1; digits < 17; ++digits) {
    const double rounded = std::stod(fmt::format("{:.{}g}", exact, digits));
    if (std::abs(rounded - exact) <= tolerance) return rounded;
  }
  return exact;
}

std::string node_text(const toml::node& n) {
  if (const std::optional<double> d = n.value_exact<double>()) return float_text(*d);
  std::ostringstream out;
  n.visit([&out](const auto& v) { out << toml::toml_formatter(v); });
  return out.str();
}

// Two numbers [a, b] (or three, [lo, hi, count], for range).
std::vector<double> numbers(const TableReader& r, const std::string& key, int count) {
  const Eigen::VectorXd v = r.vector(key, count);
  return std::vector<double>(v.data(), v.data() + v.size());
}

SweepVariable read_variable(const TableReader& r, bool random) {
  SweepVariable v;
  v.key = r.string("key");
  try {
    check_key(v.key);
  } catch (const InputError& e) {
    r.fail("key", e.what());
  }
  const char* draws[] = {"values", "range", "uniform", "normal"};
  int given = 0;
  for (const char* d : draws) given += r.has(d);
  if (given != 1) r.fail("key", "give exactly one of values, range (grid), uniform or normal (random)");
  if (r.has("values")) {
    const toml::array* a = r.raw("values")->as_array();
    if (!a || a->empty()) r.fail("values", "must be a non-empty array");
    for (const toml::node& n : *a) v.values.push_back(node_text(n));
  } else if (r.has("range")) {
    if (random) r.fail("range", "is a grid's; a random sweep draws from uniform, normal or values");
    const std::vector<double> g = numbers(r, "range", 3);
    if (!(g[2] >= 1 && g[2] <= 10000 && g[2] == std::floor(g[2])))
      r.fail("range", fmt::format("the count (third number) must be a whole number in [1, 10000] (got {})", g[2]));
    if (g[2] > 1 && !(g[0] < g[1])) r.fail("range", "needs lo < hi");
    const int count = static_cast<int>(g[2]);
    for (int k = 0; k < count; ++k)
      v.values.push_back(float_text(grid_point(g[0], g[1], k, count)));
  } else {
    const bool uniform = r.has("uniform");
    const std::string key = uniform ? "uniform" : "normal";
    if (!random) r.fail(key, "is a random sweep's (sampling = \"random\"); a grid takes values or range");
    const std::vector<double> g = numbers(r, key, 2);
    if (uniform && !(g[0] < g[1])) r.fail(key, "needs lo < hi");
    if (!uniform && !(g[1] > 0)) r.fail(key, "needs a standard deviation > 0");
    v.draw = uniform ? SweepVariable::Draw::kUniform : SweepVariable::Draw::kNormal;
    v.a = g[0];
    v.b = g[1];
  }
  r.reject_unknown_keys();
  return v;
}

// A uniform double in [0, 1) from 53 random bits: the standard fixes mt19937_64's and seed_seq's
// output, but not its distributions', so the draws are made here (the same on every platform).
double unit(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

}  // namespace

SweepSpec load_sweep_spec(const std::string& file) {
  const auto doc = std::make_shared<toml::table>(parse_toml_file(file));
  const TableReader r(doc.get(), file, "");
  SweepSpec s;
  s.file = file;
  s.name = r.string("name");
  s.description = r.string("description", "");
  const std::string scene = r.string("scene");
  check_path_text(scene, fmt::format("{}: field 'scene'", file));
  const fs::path beside = fs::path(file).parent_path() / scene;
  try {
    s.scene = fs::is_regular_file(beside) ? beside.lexically_normal().string() : resolve_scene_path(scene);
  } catch (const InputError& e) {
    r.fail("scene", fmt::format("'{}' is neither a file beside the spec nor a shipped scene", scene));
  }
  s.controllers = r.strings("controllers", {});
  if (s.controllers.empty()) r.fail("controllers", "name at least one controller");
  load_scene_plugins(load_scene(s.scene));  // the controllers named may be the base scene's plug-ins'
  for (size_t i = 0; i < s.controllers.size(); ++i) {
    try {
      find_controller(s.controllers[i]);
    } catch (const InputError& e) {
      r.fail("controllers", e.what());
    }
    for (size_t j = 0; j < i; ++j)
      if (s.controllers[j] == s.controllers[i]) r.fail("controllers", fmt::format("'{}' is named twice", s.controllers[i]));
  }
  if (r.has("duration_s")) {
    s.duration = r.number("duration_s");
    if (!(*s.duration > 0) || *s.duration > kMaxDurationS)
      r.fail("duration_s", fmt::format("must be in (0, {}] s", kMaxDurationS));
  }
  s.set = r.strings("set", {});
  const std::string sampling = r.string("sampling", "grid");
  if (sampling != "grid" && sampling != "random") r.fail("sampling", "must be \"grid\" or \"random\"");
  s.random = sampling == "random";
  s.seed = static_cast<std::uint64_t>(r.integer("seed", 0, 0, std::numeric_limits<std::int64_t>::max()));
  for (const TableReader& v : r.array_of_tables("vary")) s.variables.push_back(read_variable(v, s.random));
  if (s.variables.empty()) r.fail("vary", "give at least one [[vary]] table");
  for (size_t i = 0; i < s.variables.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (s.variables[i].key == s.variables[j].key)
        r.fail(fmt::format("vary[{}].key", i), fmt::format("'{}' is varied twice", s.variables[i].key));
  if (s.random) {
    s.cases = static_cast<std::size_t>(r.integer("cases", 0, 1, kMaxCases));
    if (!r.has("cases")) r.fail("cases", "a random sweep says how many cases it draws");
  } else {
    if (r.has("cases")) r.fail("cases", "is a random sweep's (a grid has the product of its value counts)");
    s.cases = 1;
    for (const SweepVariable& v : s.variables) {
      s.cases *= v.values.size();
      if (s.cases > kMaxCases) r.fail("vary", fmt::format("the grid has more than {} cases", kMaxCases));
    }
  }
  r.reject_unknown_keys();
  return s;
}

std::vector<std::string> sweep_case_values(const SweepSpec& spec, std::size_t index) {
  if (index >= spec.cases) throw std::out_of_range(fmt::format("case {} of {}", index, spec.cases));
  const std::size_t n = spec.variables.size();
  std::vector<std::string> out(n);
  if (!spec.random) {
    for (std::size_t v = n; v-- > 0;) {
      const std::vector<std::string>& values = spec.variables[v].values;
      out[v] = values[index % values.size()];
      index /= values.size();
    }
    return out;
  }
  std::seed_seq seq{static_cast<std::uint32_t>(spec.seed), static_cast<std::uint32_t>(spec.seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(static_cast<std::uint64_t>(index) >> 32)};
  std::mt19937_64 g(seq);
  for (std::size_t v = 0; v < n; ++v) {
    const SweepVariable& var = spec.variables[v];
    // Two draws per variable whatever its kind, so that changing one variable's draw leaves the
    // others' values as they were.
    const double u1 = unit(g), u2 = unit(g);
    switch (var.draw) {
      case SweepVariable::Draw::kValues:
        out[v] = var.values[std::min(var.values.size() - 1, static_cast<std::size_t>(u1 * static_cast<double>(var.values.size())))];
        break;
      case SweepVariable::Draw::kUniform:
        out[v] = float_text(var.a + (var.b - var.a) * u1);
        break;
      case SweepVariable::Draw::kNormal:  // Box-Muller; 1 - u1 is in (0, 1]
        out[v] = float_text(var.a + var.b * std::sqrt(-2 * std::log(1 - u1)) * std::cos(2 * M_PI * u2));
        break;
    }
  }
  return out;
}

std::vector<std::string> sweep_case_overrides(const SweepSpec& spec, std::size_t index) {
  std::vector<std::string> out = spec.set;
  const std::vector<std::string> values = sweep_case_values(spec, index);
  for (std::size_t v = 0; v < values.size(); ++v) out.push_back(spec.variables[v].key + "=" + values[v]);
  return out;
}

Scene load_sweep_case(const SweepSpec& spec, std::size_t index) {
  const std::vector<std::string> overrides = sweep_case_overrides(spec, index);
  try {
    return load_validated_scene(spec.scene, overrides);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: case {} ({}): {}", spec.file, index,
                                 join_names({overrides.end() - static_cast<std::ptrdiff_t>(spec.variables.size()), overrides.end()}),
                                 e.what()));
  }
}

RunResult run_sweep_case(const SweepSpec& spec, std::size_t index, const std::string& controller) {
  const Scene scene = load_sweep_case(spec, index);
  SceneStepper stepper(scene, controller);
  RunOptions options;
  options.duration = spec.duration.value_or(-1);
  return run_scene(stepper, scene, options);
}

std::string standalone_scene_text(const Scene& scene) {
  toml::table doc = *scene.document;
  const fs::path dir = fs::absolute(fs::path(scene.file)).parent_path();
  const auto absolute = [&dir](toml::node* n) {
    if (n && n->is_string()) *n->as_string() = (dir / n->as_string()->get()).lexically_normal().string();
  };
  doc.insert_or_assign("model", fs::absolute(scene.model_file).lexically_normal().string());
  if (toml::table* path = doc["path"].as_table()) absolute(path->get("file"));
  if (toml::array* plugins = doc["plugins"].as_array())
    for (toml::node& p : *plugins) absolute(&p);
  if (toml::table* controllers = doc["controllers"].as_table())
    for (auto& [name, table] : *controllers)
      if (table.is_table()) absolute(table.as_table()->get("weights"));
  std::ostringstream out;
  out << toml::toml_formatter(doc) << "\n";
  return out.str();
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  std::size_t i = 0, n = 0;
  const auto whole = [](const std::string& t, std::size_t& out) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    out = std::stoul(t);
    return true;
  };
  if (slash == std::string::npos || !whole(text.substr(0, slash), i) || !whole(text.substr(slash + 1), n) || n == 0)
    throw InputError(fmt::format("--shard '{}': give I/N, shard I of N counted from 0 (e.g. 0/4)", text));
  if (i >= n) throw InputError(fmt::format("--shard '{}': shard {} is out of range (0 to {})", text, i, n - 1));
  return {i, n};
}

}  // namespace armsim
