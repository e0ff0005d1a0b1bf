// A sweep: one base scene, some of its keys (dotted names, as --set takes them) varied over a grid
// or drawn at random, every listed controller run on every case. A case is reproducible from its
// index and the sweep's seed alone (so shards, resumed runs and a cluster's tasks agree), and is
// written out as the exact scene it ran, so that `armsim run` reruns it alone.
//
// The spec (TOML, read as strictly as a scene; models/sweeps/README.md lists its keys):
//   name, description, scene (a shipped scene's name or a file relative to the spec),
//   controllers = [...], duration_s (optional), set = ["KEY=VALUE", ...] (every case),
//   sampling = "grid" | "random", seed, cases (random: how many),
//   [[vary]] key = "events[0].payload_kg" and one of
//     values = [...]            grid: each value; random: one of them, each equally likely
//     range = [lo, hi, count]   grid: count evenly spaced numbers from lo to hi
//     uniform = [lo, hi]        random
//     normal = [mean, sd]       random
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

struct SweepVariable {
  enum class Draw { kValues, kUniform, kNormal };
  std::string key;
  Draw draw = Draw::kValues;
  std::vector<std::string> values;  // kValues: each as TOML text
  double a = 0, b = 0;              // kUniform: [a, b]; kNormal: mean a, standard deviation b
};

struct SweepSpec {
  std::string file, name, description;
  std::string scene;  // the base scene's file
  std::vector<std::string> controllers, set;
  std::optional<double> duration;
  bool random = false;
  std::uint64_t seed = 0;
  std::size_t cases = 0;  // grid: the product of the variables' value counts
  std::vector<SweepVariable> variables;
};

// Reads and checks the spec (the keys, the controllers' names, the draws); InputError naming the
// file and field. The cases themselves are checked by check_sweep_cases.
SweepSpec load_sweep_spec(const std::string& file);

// The value case `index` gives each variable, as TOML text: a grid in mixed radix (the last
// variable fastest), random draws from a generator seeded by (seed, index).
std::vector<std::string> sweep_case_values(const SweepSpec& spec, std::size_t index);
// The case's --set assignments: the spec's `set`, then KEY=VALUE per variable.
std::vector<std::string> sweep_case_overrides(const SweepSpec& spec, std::size_t index);
// The case's scene, loaded and checked (controllers included); InputError naming the spec, the
// case and the scene's message.
Scene load_sweep_case(const SweepSpec& spec, std::size_t index);

// One run of a sweep: `controller` on case `index`, for the spec's duration (the scene's when the
// spec gives none). What `armsim sweep` runs and its benchmark measures.
RunResult run_sweep_case(const SweepSpec& spec, std::size_t index, const std::string& controller);

// The text of a scene file that loads as `scene` does from anywhere: its document (overrides
// applied) with the file names it holds (model, path.file, controllers.*.weights) made absolute.
std::string standalone_scene_text(const Scene& scene);

// "I/N" -> {I, N} with 0 <= I < N; InputError naming --shard otherwise. A shard runs the cases
// whose index is I modulo N.
std::pair<std::size_t, std::size_t> parse_shard(const std::string& text);

}  // namespace armsim
