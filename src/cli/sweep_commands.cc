// armsim sweep and armsim merge: every controller of a sweep spec on every case of it, in parallel
// on one machine, as one shard of many (--shard I/N: the cases whose index is I modulo N), or as a
// Slurm job array (--slurm). Each run's summary is written atomically as soon as it ends, so an
// interrupted sweep resumes (--resume) where it stopped; merge builds one table and report from
// all the cases, the same bytes however the cases were split.
//
// OUT/sweep.toml      the spec as given (a copy)
// OUT/sweep.json      what merge needs: the base scene, controllers, swept keys, case count
// OUT/cases/NNNNNN/   scene.toml (the case's exact scene: `armsim run` reruns it alone), case.json
//                     (its index, values and --set assignments), CONTROLLER.json (summary.json)
//                     and, with --series, CONTROLLER/ (what `armsim run` writes)
// OUT/results.csv     one row per case and controller: the swept values, the metrics (no timing)
// OUT/timing.csv      the same rows' wall-clock figures (they vary run to run)
// OUT/report/         report.md, report.json, report.csv, figures/ (report/sweep_report.h)
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <unistd.h>

#include "commands.h"
#include <armsim/controllers/controller.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>
#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>
#include <armsim/report/sweep_report.h>
#include <armsim/sim/sweep.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

struct SweepOptions {
  std::string spec, out, shard, partition, time_limit;
  int jobs = 0, shards = 0;
  bool resume = false, quiet = false, no_figures = false, series = false, slurm = false, submit = false, wait = false;
} so;

struct MergeOptions {
  std::string dir;
  bool no_figures = false, quiet = false;
} mo;

std::string case_dir(const std::string& out, std::size_t index) { return fmt::format("{}/cases/{:06d}", out, index); }

nlohmann::json read_json(const std::string& path) {
  try {
    return nlohmann::json::parse(read_whole_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: not valid JSON ({})", path, e.what()));
  }
}

// A finished run: its summary exists and parses (write_file renames complete files into place, so
// a summary is whole or absent; a parse failure means someone else wrote it).
bool finished(const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return false;
  read_json(file);
  return true;
}

// sweep.toml and sweep.json: every shard writes the same bytes, perhaps at the same instant, so
// each through its own temporary (write_file's NAME.partial would be shared) renamed into place.
void write_shared_file(const std::string& path, const std::string& text) {
  const std::string temp = fmt::format("{}.partial-{}", path, getpid());
  std::error_code ec;
  try {
    write_whole_file(temp, text);
  } catch (...) {
    fs::remove(temp, ec);
    throw;
  }
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp);
    throw std::runtime_error(fmt::format("{}: cannot rename {} into place ({})", path, temp, ec.message()));
  }
}

// OUT may hold this very sweep (a resumed one, other shards), never anything else.
void check_sweep_directory(const std::string& out, const std::string& spec_text) {
  check_path_option(out, "--out");
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw InputError(fmt::format("--out {}: exists and is not a directory", out));
  if (fs::is_empty(out, ec)) return;
  const std::string copy = out + "/sweep.toml";
  if (!fs::is_regular_file(copy, ec))
    throw InputError(fmt::format("--out {}: exists and holds no sweep (no sweep.toml); give a new or empty directory", out));
  if (read_whole_file(copy) != spec_text)
    throw InputError(fmt::format("--out {}: holds another sweep (its sweep.toml differs from the spec); give another directory", out));
}

nlohmann::json sweep_json(const SweepSpec& spec) {
  nlohmann::json j;
  j["name"] = spec.name;
  j["description"] = spec.description;
  j["spec"] = fs::absolute(spec.file).lexically_normal().string();
  j["scene"] = fs::absolute(spec.scene).lexically_normal().string();
  j["controllers"] = spec.controllers;
  j["variables"] = nlohmann::json::array();
  for (const SweepVariable& v : spec.variables) j["variables"].push_back(v.key);
  j["cases"] = spec.cases;
  j["sampling"] = spec.random ? "random" : "grid";
  j["seed"] = spec.seed;
  j["set"] = spec.set;
  j["duration_s"] = spec.duration ? nlohmann::json(*spec.duration) : nlohmann::json();
  return j;
}

// What a case's runs read, prepared (and checked) before anything is written.
struct PreparedCase {
  std::size_t index;
  std::string scene_text;
  nlohmann::json description;
};

std::vector<PreparedCase> prepare_cases(const SweepSpec& spec, std::size_t shard, std::size_t shards, bool quiet) {
  std::vector<PreparedCase> cases;
  BatchProgress progress((spec.cases + shards - 1 - shard) / shards, "checking cases", quiet);
  for (std::size_t i = shard; i < spec.cases; i += shards) {
    const Scene scene = load_sweep_case(spec, i);
    // Each controller built once on the first case: a variant without its table, a bad name.
    if (cases.empty())
      for (const std::string& c : spec.controllers) {
        try {
          SceneStepper stepper(scene, c);
        } catch (const InputError& e) {
          throw InputError(fmt::format("{}: field 'controllers': {}", spec.file, e.what()));
        }
      }
    PreparedCase p{i, fmt::format("# Case {} of sweep '{}' ({}): the base scene {} with\n#   {}\n", i, spec.name, spec.file,
                                  spec.scene, fmt::format("{}", fmt::join(sweep_case_overrides(spec, i), "\n#   "))) +
                          standalone_scene_text(scene),
                   {}};
    p.description["case"] = i;
    const std::vector<std::string> values = sweep_case_values(spec, i);
    for (std::size_t v = 0; v < values.size(); ++v) p.description["values"][spec.variables[v].key] = values[v];
    p.description["overrides"] = sweep_case_overrides(spec, i);
    cases.push_back(std::move(p));
    progress.done();
  }
  progress.finish();
  return cases;
}

// ---- merge ----------------------------------------------------------------------------------

double number_of(const std::string& toml_text) {
  try {
    const toml::table t = toml::parse("v = " + toml_text);
    if (const std::optional<double> d = t["v"].value<double>()) return *d;
  } catch (const toml::parse_error&) {
  }
  return std::nan("");
}

std::string csv_cell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  return "\"" + replace_all(s, "\"", "\"\"") + "\"";
}

std::string number_cell(const nlohmann::json& summary, const std::string& key) {
  const nlohmann::json::json_pointer p("/" + replace_all(key, ".", "/"));
  if (!summary.contains(p) || !summary.at(p).is_number()) return "";
  return fmt::format("{}", summary.at(p).get<double>());
}

// Reads OUT's cases into a table; runtime_error listing the runs that are missing.
SweepTable read_sweep_table(const std::string& out) {
  const nlohmann::json meta = read_json(out + "/sweep.json");
  SweepTable t;
  try {
    t.variables = meta.at("variables").get<std::vector<std::string>>();
    t.controllers = meta.at("controllers").get<std::vector<std::string>>();
    t.cases = meta.at("cases").get<std::size_t>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}/sweep.json: {}", out, e.what()));
  }
  std::vector<std::string> missing;
  for (std::size_t c = 0; c < t.cases; ++c) {
    const std::string dir = case_dir(out, c);
    std::error_code ec;
    const bool described = fs::is_regular_file(dir + "/case.json", ec);
    const nlohmann::json description = described ? read_json(dir + "/case.json") : nlohmann::json();
    for (const std::string& v : t.variables) {
      const std::string text = described ? description["values"].value(v, "") : "";
      t.texts.push_back(text);
      t.numbers.push_back(number_of(text));
    }
    for (const std::string& controller : t.controllers) {
      const std::string file = dir + "/" + controller + ".json";
      if (!described || !fs::is_regular_file(file, ec)) {
        missing.push_back(fmt::format("{}/{}", c, controller));
        t.summaries.emplace_back();
      } else {
        t.summaries.push_back(read_json(file));
      }
    }
  }
  if (!missing.empty())
    throw std::runtime_error(fmt::format("{}: {} of {} runs have no result yet (case/controller: {}{}); run the missing "
                                         "shards, or armsim sweep SPEC --out {} --resume",
                                         out, missing.size(), t.cases * t.controllers.size(),
                                         join_names({missing.begin(), missing.begin() + std::min<std::ptrdiff_t>(8, missing.size())}),
                                         missing.size() > 8 ? ", ..." : "", out));
  return t;
}

// results.csv (deterministic columns) and timing.csv (wall-clock ones), one row per run.
std::pair<std::string, std::string> results_csv(const SweepTable& t) {
  std::string head = "case,controller";
  for (const std::string& v : t.variables) head += "," + csv_cell(v);
  std::string results = head + ",complete", timing = head + ",wall_time_s";
  for (const MetricColumn& m : metric_columns()) (m.machine_dependent ? timing : results) += "," + m.key;
  results += "\n";
  timing += "\n";
  for (std::size_t c = 0; c < t.cases; ++c)
    for (std::size_t k = 0; k < t.controllers.size(); ++k) {
      const nlohmann::json& s = t.summary(c, k);
      std::string row = fmt::format("{},{}", c, csv_cell(t.controllers[k]));
      for (std::size_t v = 0; v < t.variables.size(); ++v) row += "," + csv_cell(t.texts[c * t.variables.size() + v]);
      std::string r = row + "," + (s.value("complete", false) ? "true" : "false");
      std::string w = row + "," + number_cell(s, "wall_time_s");
      for (const MetricColumn& m : metric_columns()) (m.machine_dependent ? w : r) += "," + number_cell(s, m.key);
      results += r + "\n";
      timing += w + "\n";
    }
  return {results, timing};
}

// Writes OUT/results.csv, OUT/timing.csv and OUT/report/; returns how many runs did not complete.
std::size_t merge_sweep(const std::string& out, bool figures, bool quiet) {
  const SweepTable table = read_sweep_table(out);
  const std::string gnuplot = figures ? find_plot_program() : "";
  const auto [results, timing] = results_csv(table);
  {
    Staged report(out + "/report", Staged::Kind::kDirectory, "the sweep's report");
    write_sweep_report(table, report.path(), gnuplot);
    report.commit("armsim merge");
  }
  write_file(out + "/results.csv", results);
  write_file(out + "/timing.csv", timing);
  std::size_t incomplete = 0;
  for (const nlohmann::json& s : table.summaries) incomplete += !s.value("complete", false);
  if (!quiet) {
    const std::string md = sweep_markdown(table);
    fmt::print("{}\n", md.substr(0, md.find("\n## ", 1)));
  }
  fmt::print("{} cases x {} controllers: {}/results.csv, {}/report/report.md{}\n", table.cases, table.controllers.size(),
             out, out, figures ? fmt::format(", figures in {}/report/figures/", out) : "");
  return incomplete;
}

int merge_exit(std::size_t incomplete, const std::string& out) {
  if (incomplete == 0) return 0;
  fmt::print(stderr, "armsim: run-time failure: {} runs did not complete (the plant became unstable; results.csv says "
                     "which: complete = false); outputs in {}\n", incomplete, out);
  return 1;
}

// ---- Slurm ----------------------------------------------------------------------------------

std::string shell_quote(const std::string& s) { return "'" + replace_all(s, "'", "'\\''") + "'"; }

std::string self_executable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find armsim's own executable (/proc/self/exe): " + ec.message());
  return self.string();
}

int write_slurm(const SweepSpec& spec, const std::string& spec_text) {
  const std::size_t shards = std::min<std::size_t>(so.shards > 0 ? static_cast<std::size_t>(so.shards) : 8, spec.cases);
  std::string sbatch;
  if (so.submit) {
    sbatch = find_executable("sbatch");
    if (sbatch.empty())
      throw InputError("--submit: sbatch is not on PATH (is Slurm installed here?); without --submit, --slurm only "
                       "writes the job scripts");
  }
  const std::string out = fs::absolute(so.out).lexically_normal().string();
  const std::string self = self_executable(), spec_file = fs::absolute(spec.file).lexically_normal().string();
  std::string options;
  if (!so.partition.empty()) options += "#SBATCH --partition=" + so.partition + "\n";
  if (!so.time_limit.empty()) options += "#SBATCH --time=" + so.time_limit + "\n";
  const int cpus = std::max(1, so.jobs);
  std::string plugins;  // the command line's, passed on (a scene's are loaded from the scene)
  for (const std::string& a : plugin_arguments()) plugins += " " + shell_quote(a);
  const std::string array = fmt::format(
      "#!/bin/bash\n"
      "# armsim sweep '{}' as a Slurm job array: task I runs shard I of {} (cases I, I+{}, ...).\n"
      "# Written by armsim sweep --slurm; submit with: sbatch {}/slurm/sweep.sbatch, then merge.sbatch\n"
      "# with --dependency=afterany:JOBID (armsim sweep --slurm --submit does both).\n"
      "#SBATCH --job-name=armsim-{}\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task={}\n"
      "#SBATCH --output={}/slurm/shard-%a.log\n{}"
      "exec {} sweep {} --out {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --resume --jobs {} --quiet{}\n",
      spec.name, shards, shards, out, spec.name, shards - 1, cpus, out, options, shell_quote(self), shell_quote(spec_file),
      shell_quote(out), shards, cpus, plugins);
  const std::string merge = fmt::format(
      "#!/bin/bash\n# Merges the shards of armsim sweep '{}' once the array has ended.\n"
      "#SBATCH --job-name=armsim-{}-merge\n#SBATCH --output={}/slurm/merge.log\n{}"
      "exec {} merge {}{}{}\n",
      spec.name, spec.name, out, options, shell_quote(self), shell_quote(out), so.no_figures ? " --no-figures" : "", plugins);
  fs::create_directories(out + "/slurm");
  write_file(out + "/sweep.toml", spec_text);
  write_file(out + "/sweep.json", sweep_json(spec).dump(2) + "\n");
  write_file(out + "/slurm/sweep.sbatch", array);
  write_file(out + "/slurm/merge.sbatch", merge);
  fmt::print("wrote {0}/slurm/sweep.sbatch ({1} array tasks) and {0}/slurm/merge.sbatch\n", out, shards);
  if (!so.submit) {
    fmt::print("submit: job=$(sbatch --parsable {0}/slurm/sweep.sbatch) && sbatch --dependency=afterany:$job {0}/slurm/merge.sbatch\n", out);
    return 0;
  }
  std::string job;
  int status = run_child({sbatch, "--parsable", out + "/slurm/sweep.sbatch"}, "", &job);
  job = job.substr(0, job.find_first_of(";\n"));
  if (status != 0 || job.empty()) {
    fmt::print(stderr, "armsim: run-time failure: sbatch {}/slurm/sweep.sbatch failed ({})\n", out, describe_status(status));
    return 1;
  }
  std::vector<std::string> merge_args{sbatch, "--parsable", "--dependency=afterany:" + job};
  if (so.wait) merge_args.push_back("--wait");
  merge_args.push_back(out + "/slurm/merge.sbatch");
  fmt::print("submitted the array as job {}{}\n", job, so.wait ? "; waiting for the merge" : "");
  std::fflush(stdout);
  std::string merge_job;
  status = run_child(merge_args, "", &merge_job);
  merge_job = merge_job.substr(0, merge_job.find_first_of(";\n"));
  if (status != 0) {
    fmt::print(stderr, "armsim: run-time failure: the merge job {} failed ({}); see {}/slurm/merge.log\n", merge_job,
               describe_status(status), out);
    return 1;
  }
  fmt::print("merge job {}{}\n", merge_job, so.wait ? fmt::format(" done: {}/results.csv", out) : " queued after it");
  return 0;
}

// ---- sweep ----------------------------------------------------------------------------------

int command_sweep() {
  check_path_text(so.spec, "SPEC");
  const SweepSpec spec = load_sweep_spec(so.spec);
  const std::string spec_text = read_whole_file(so.spec);
  const auto [shard, shards] = so.shard.empty() ? std::pair<std::size_t, std::size_t>{0, 1} : parse_shard(so.shard);
  if (so.slurm && !so.shard.empty()) throw InputError("--slurm writes one job per shard: give no --shard");
  if (!so.slurm && (so.submit || so.shards || !so.partition.empty() || !so.time_limit.empty()))
    throw InputError("--submit, --shards, --partition and --time go with --slurm");
  if (so.wait && !so.submit) throw InputError("--wait goes with --submit");
  check_sweep_directory(so.out, spec_text);
  const std::vector<PreparedCase> cases = prepare_cases(spec, shard, shards, so.quiet);
  if (so.slurm) return write_slurm(spec, spec_text);
  const std::string gnuplot = (so.no_figures || shards > 1) ? "" : find_plot_program();

  // The runs of this shard, and which of them are done already.
  struct Task {
    std::size_t case_slot, controller;
  };
  std::vector<Task> tasks;
  std::size_t done_before = 0;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (std::size_t k = 0; k < spec.controllers.size(); ++k) {
      if (finished(case_dir(so.out, cases[c].index) + "/" + spec.controllers[k] + ".json")) {
        if (!so.resume)
          throw InputError(fmt::format("--out {}: holds results of this sweep already (case {}); --resume continues it",
                                       so.out, cases[c].index));
        ++done_before;
        continue;
      }
      tasks.push_back({c, k});
    }

  fs::create_directories(so.out + "/cases");
  write_shared_file(so.out + "/sweep.toml", spec_text);
  write_shared_file(so.out + "/sweep.json", sweep_json(spec).dump(2) + "\n");
  for (const PreparedCase& p : cases) {
    const std::string dir = case_dir(so.out, p.index);
    fs::create_directories(dir);
    write_file(dir + "/scene.toml", p.scene_text);
    write_file(dir + "/case.json", p.description.dump(2) + "\n");
  }

  const std::size_t total = tasks.size() + done_before;
  if (!so.quiet && done_before)
    fmt::print(stderr, "{}: {} of {} runs done already; running the other {}\n", so.out, done_before, total, tasks.size());
  BatchProgress progress(total, fmt::format("sweep {}{}", spec.name, shards > 1 ? fmt::format(" {}/{}", shard, shards) : ""),
                         so.quiet, done_before);
  parallel_for(tasks.size(), pool_size(so.jobs), [&](std::size_t i) {
    const PreparedCase& p = cases[tasks[i].case_slot];
    const std::string& controller = spec.controllers[tasks[i].controller];
    const RunResult r = run_sweep_case(spec, p.index, controller);
    const std::string dir = case_dir(so.out, p.index);
    if (so.series) {
      Staged run(dir + "/" + controller, Staged::Kind::kDirectory);
      write_run(r, run.path());
      run.commit("armsim sweep", !r.complete);
    }
    // Interrupted mid-run: the run is not a result (it would not equal an uninterrupted one).
    if (r.stop_signal) return;
    write_file(dir + "/" + controller + ".json", summary_json(r).dump(2) + "\n");
    progress.done();
  });
  progress.finish();
  if (const int sig = interrupt_signal()) {
    fmt::print(stderr, "armsim: stopped by {}: finished runs are kept in {}; armsim sweep {} --out {} --resume continues\n",
               signal_name(sig), so.out, so.spec, so.out);
    return 128 + sig;
  }
  if (shards > 1) {
    fmt::print("shard {}/{}: {} cases, {} runs in {}; when every shard is done: armsim merge {}\n", shard, shards,
               cases.size(), total, so.out, so.out);
    return 0;
  }
  return merge_exit(merge_sweep(so.out, !so.no_figures, so.quiet), so.out);
}

int command_merge() {
  check_path_text(mo.dir, "DIR");
  std::error_code ec;
  if (!fs::is_regular_file(mo.dir + "/sweep.json", ec))
    throw InputError(fmt::format("{}: not a sweep's output directory (no sweep.json)", mo.dir));
  if (!mo.no_figures) find_plot_program();
  try {
    return merge_exit(merge_sweep(mo.dir, !mo.no_figures, mo.quiet), mo.dir);
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    if (interrupt_signal()) throw;
    fmt::print(stderr, "armsim: {}\n", e.what());
    return 1;
  }
}

}  // namespace

void add_sweep_commands(CLI::App& app, CommandActions& actions) {
  CLI::App* sweep = app.add_subcommand(
      "sweep",
      "Run every controller of a sweep spec (models/sweeps/*.toml) on every case of it: a base scene with\n"
      "keys varied over a grid or drawn at random. Writes OUT/cases/NNNNNN/ (each case's exact scene and each\n"
      "run's summary, atomically: --resume continues an interrupted sweep), then OUT/results.csv and\n"
      "OUT/report/ (statistics per controller, metric and swept variable; paired comparisons; figures).\n"
      "Past one machine: --shard I/N runs one slice (then armsim merge OUT), --slurm writes a Slurm job array.");
  sweep->add_option("spec", so.spec, "Sweep spec (TOML; models/sweeps/README.md)")->required();
  sweep->add_option("--out,-o", so.out, "Output directory (new, empty, or this sweep's with --resume / other shards)")->required();
  sweep->add_option("--jobs,-j", so.jobs, "Runs at once (default: one per core; with --slurm: CPUs per array task)")
      ->check(CLI::Range(1, 1024));
  sweep->add_flag("--resume", so.resume, "Skip the runs whose results OUT holds already");
  sweep->add_option("--shard", so.shard, "Run shard I of N (cases I, I+N, ...), e.g. 0/4; then armsim merge OUT");
  sweep->add_flag("--series", so.series, "Also keep each run's time series (OUT/cases/NNNNNN/CONTROLLER/)");
  sweep->add_flag("--slurm", so.slurm, "Write OUT/slurm/sweep.sbatch (an sbatch --array job, one task per shard) and merge.sbatch");
  sweep->add_option("--shards", so.shards, "With --slurm: array tasks (default 8, at most the cases)")->check(CLI::Range(1, 100000));
  sweep->add_option("--partition", so.partition, "With --slurm: the partition (#SBATCH --partition)");
  sweep->add_option("--time", so.time_limit, "With --slurm: each task's time limit (#SBATCH --time, e.g. 1:00:00)");
  sweep->add_flag("--submit", so.submit, "With --slurm: submit the array and the merge (dependency afterany)");
  sweep->add_flag("--wait", so.wait, "With --submit: wait until the merge job has ended (its status is armsim's)");
  sweep->add_flag("--quiet,-q", so.quiet, "No progress on stderr");
  sweep->add_flag("--no-figures", so.no_figures, "Do not draw the report's figures (needs gnuplot)");
  add_plugin_option(sweep);
  actions[sweep] = command_sweep;

  CLI::App* merge = app.add_subcommand(
      "merge", "Combine a sweep's cases (all shards) into OUT/results.csv, OUT/timing.csv and OUT/report/;\n"
               "the same bytes as an unsharded sweep. Exit 1 if runs are missing or did not complete.");
  merge->add_option("dir", mo.dir, "The sweep's output directory")->required();
  merge->add_flag("--no-figures", mo.no_figures, "Do not draw the report's figures");
  merge->add_flag("--quiet,-q", mo.quiet, "Print only where the outputs are");
  add_plugin_option(merge);
  actions[merge] = command_merge;
}

}  // namespace armsim
