#include "sweep.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <armsim/config/config.h>
#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/parallel.h>
#include <armsim/core/staging.h>
#include <armsim/core/subprocess.h>
#include <armsim/core/text.h>
#include <armsim/experiment/inputs.h>
#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>
#include <armsim/report/sweep_report.h>
#include <armsim/sim/sweep.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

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
void check_sweep_directory(const std::string& out, const std::string& spec_text, const std::string& option) {
  check_path_option(out, option);
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw InputError(fmt::format("{} {}: exists and is not a directory", option, out));
  if (fs::is_empty(out, ec)) return;
  const std::string copy = out + "/sweep.toml";
  if (!fs::is_regular_file(copy, ec))
    throw InputError(fmt::format("{} {}: exists and holds no sweep (no sweep.toml); give a new or empty directory", option, out));
  if (read_whole_file(copy) != spec_text)
    throw InputError(fmt::format("{} {}: holds another sweep (its sweep.toml differs from the spec); give another directory", option, out));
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

// The number a swept value's TOML text holds; NaN for any other value (a string, an array).
double number_of(const std::string& toml_text) {
  toml::table parsed;
  apply_override(parsed, "v=" + toml_text, "value");  // a text that is no TOML value becomes a string
  if (const std::optional<double> d = parsed["v"].value<double>()) return *d;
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

// The spec and the shard checked, OUT checked against the spec, the cases prepared: what a sweep
// and its Slurm jobs both do before writing anything.
struct CheckedSweep {
  SweepSpec spec;
  std::string spec_text;
  std::size_t shard = 0, shards = 1;
  std::vector<PreparedCase> cases;
};

CheckedSweep check_sweep(const SweepOptions& o) {
  check_path_text(o.spec, o.spec_name);
  CheckedSweep c{load_sweep_spec(o.spec), read_whole_file(o.spec), 0, 1, {}};
  if (!o.shard.empty()) std::tie(c.shard, c.shards) = parse_shard(o.shard);
  check_sweep_directory(o.out, c.spec_text, o.option_prefix + "out");
  c.cases = prepare_cases(c.spec, c.shard, c.shards, o.quiet);
  return c;
}

std::string shell_quote(const std::string& s) { return "'" + replace_all(s, "'", "'\\''") + "'"; }


}  // namespace

MergeResult merge_sweep(const MergeOptions& o) {
  check_path_text(o.dir, o.dir_name);
  std::error_code ec;
  if (!fs::is_regular_file(o.dir + "/sweep.json", ec))
    throw InputError(fmt::format("{}: not a sweep's output directory (no sweep.json)", o.dir));
  const std::string gnuplot = o.figures ? find_plot_program() : "";
  const SweepTable table = read_sweep_table(o.dir);
  const auto [results, timing] = results_csv(table);
  {
    Staged report(o.dir + "/report", Staged::Kind::kDirectory, "the sweep's report");
    write_sweep_report(table, report.path(), gnuplot);
    report.commit("armsim merge");
  }
  write_file(o.dir + "/results.csv", results);
  write_file(o.dir + "/timing.csv", timing);
  MergeResult r;
  r.cases = table.cases;
  r.controllers = table.controllers.size();
  for (const nlohmann::json& s : table.summaries) r.incomplete += !s.value("complete", false);
  r.out = o.dir;
  const std::string md = sweep_markdown(table);
  r.summary = md.substr(0, md.find("\n## ", 1));
  r.figures = o.figures;
  return r;
}

SweepResult run_sweep(const SweepOptions& o) {
  const CheckedSweep checked = check_sweep(o);
  const SweepSpec& spec = checked.spec;
  const std::vector<PreparedCase>& cases = checked.cases;
  SweepResult result;
  result.shard = checked.shard;
  result.shards = checked.shards;
  result.cases = cases.size();
  // A shard draws no figures: merge does, once every shard is done.
  if (o.figures && checked.shards == 1) find_plot_program();
  const std::size_t jobs = checked_pool_size(o.jobs, o.option_prefix + "jobs");

  // The runs of this shard, and which of them are done already.
  struct Task {
    std::size_t case_slot, controller;
  };
  std::vector<Task> tasks;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (std::size_t k = 0; k < spec.controllers.size(); ++k) {
      if (finished(case_dir(o.out, cases[c].index) + "/" + spec.controllers[k] + ".json")) {
        if (!o.resume)
          throw InputError(fmt::format("{}out {}: holds results of this sweep already (case {}); {}resume continues it",
                                       o.option_prefix, o.out, cases[c].index, o.option_prefix));
        ++result.done_before;
        continue;
      }
      tasks.push_back({c, k});
    }

  fs::create_directories(o.out + "/cases");
  write_shared_file(o.out + "/sweep.toml", checked.spec_text);
  write_shared_file(o.out + "/sweep.json", sweep_json(spec).dump(2) + "\n");
  for (const PreparedCase& p : cases) {
    const std::string dir = case_dir(o.out, p.index);
    fs::create_directories(dir);
    write_file(dir + "/scene.toml", p.scene_text);
    write_file(dir + "/case.json", p.description.dump(2) + "\n");
  }

  result.runs = tasks.size() + result.done_before;
  if (!o.quiet && result.done_before)
    fmt::print(stderr, "{}: {} of {} runs done already; running the other {}\n", o.out, result.done_before, result.runs,
               tasks.size());
  BatchProgress progress(result.runs,
                         fmt::format("sweep {}{}", spec.name,
                                     checked.shards > 1 ? fmt::format(" {}/{}", checked.shard, checked.shards) : ""),
                         o.quiet, result.done_before);
  parallel_for(tasks.size(), jobs, [&](std::size_t i) {
    const PreparedCase& p = cases[tasks[i].case_slot];
    const std::string& controller = spec.controllers[tasks[i].controller];
    const RunResult r = run_sweep_case(spec, p.index, controller);
    const std::string dir = case_dir(o.out, p.index);
    if (o.series) {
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
  if ((result.stop_signal = interrupt_signal())) return result;
  if (checked.shards == 1) {
    MergeOptions m;
    m.dir = o.out;
    m.figures = o.figures;
    result.merged = merge_sweep(m);
  }
  return result;
}

SlurmResult write_slurm_jobs(const SweepOptions& o, const SlurmOptions& so) {
  const CheckedSweep checked = check_sweep(o);
  const SweepSpec& spec = checked.spec;
  const std::function<void(const std::string&)> notice = so.notice ? so.notice : [](const std::string& line) {
    fmt::print("{}\n", line);
    std::fflush(stdout);
  };
  SlurmResult result;
  result.shards = std::min<std::size_t>(so.shards > 0 ? static_cast<std::size_t>(so.shards) : 8, spec.cases);
  const std::size_t shards = result.shards;
  std::string sbatch;
  if (so.submit) {
    sbatch = find_executable("sbatch");
    if (sbatch.empty())
      throw InputError(fmt::format("{0}submit: sbatch is not on PATH (is Slurm installed here?); without {0}submit, "
                                   "{0}slurm only writes the job scripts", o.option_prefix));
  }
  const std::string out = fs::absolute(o.out).lexically_normal().string();
  result.out = out;
  const std::string self = so.executable.empty() ? this_program() : so.executable;
  const std::string spec_file = fs::absolute(spec.file).lexically_normal().string();
  std::string options;
  if (!so.partition.empty()) options += "#SBATCH --partition=" + so.partition + "\n";
  if (!so.time_limit.empty()) options += "#SBATCH --time=" + so.time_limit + "\n";
  const int cpus = std::max(1, o.jobs);
  std::string extra;  // the plug-ins loaded, passed on (a scene's are loaded from the scene)
  for (const std::string& a : plugin_arguments()) extra += " " + shell_quote(a);
  const std::string array = fmt::format(
      "#!/bin/bash\n"
      "# armsim sweep '{}' as a Slurm job array: task I runs shard I of {} (cases I, I+{}, ...).\n"
      "# Written by armsim sweep --slurm; submit with: sbatch {}/slurm/sweep.sbatch, then merge.sbatch\n"
      "# with --dependency=afterany:JOBID (armsim sweep --slurm --submit does both).\n"
      "#SBATCH --job-name=armsim-{}\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task={}\n"
      "#SBATCH --output={}/slurm/shard-%a.log\n{}"
      "exec {} sweep {} --out {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --resume --jobs {} --quiet{}\n",
      spec.name, shards, shards, out, spec.name, shards - 1, cpus, out, options, shell_quote(self), shell_quote(spec_file),
      shell_quote(out), shards, cpus, extra);
  const std::string merge = fmt::format(
      "#!/bin/bash\n# Merges the shards of armsim sweep '{}' once the array has ended.\n"
      "#SBATCH --job-name=armsim-{}-merge\n#SBATCH --output={}/slurm/merge.log\n{}"
      "exec {} merge {}{}{}\n",
      spec.name, spec.name, out, options, shell_quote(self), shell_quote(out), o.figures ? "" : " --no-figures", extra);
  fs::create_directories(out + "/slurm");
  write_file(out + "/sweep.toml", checked.spec_text);
  write_file(out + "/sweep.json", sweep_json(spec).dump(2) + "\n");
  write_file(out + "/slurm/sweep.sbatch", array);
  write_file(out + "/slurm/merge.sbatch", merge);
  notice(fmt::format("wrote {0}/slurm/sweep.sbatch ({1} array tasks) and {0}/slurm/merge.sbatch", out, shards));
  if (!so.submit) return result;
  int status = run_child({sbatch, "--parsable", out + "/slurm/sweep.sbatch"}, "", &result.array_job);
  result.array_job = result.array_job.substr(0, result.array_job.find_first_of(";\n"));
  if (status != 0 || result.array_job.empty()) {
    result.failure = fmt::format("sbatch {}/slurm/sweep.sbatch failed ({})", out, describe_status(status));
    return result;
  }
  std::vector<std::string> merge_args{sbatch, "--parsable", "--dependency=afterany:" + result.array_job};
  if (so.wait) merge_args.push_back("--wait");
  merge_args.push_back(out + "/slurm/merge.sbatch");
  notice(fmt::format("submitted the array as job {}{}", result.array_job, so.wait ? "; waiting for the merge" : ""));
  status = run_child(merge_args, "", &result.merge_job);
  result.merge_job = result.merge_job.substr(0, result.merge_job.find_first_of(";\n"));
  if (status != 0)
    result.failure = fmt::format("the merge job {} failed ({}); see {}/slurm/merge.log", result.merge_job,
                                 describe_status(status), out);
  return result;
}

}  // namespace armsim
