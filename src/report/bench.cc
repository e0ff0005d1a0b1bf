#include <armsim/report/bench.h>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <functional>
#include <fstream>
#include <set>
#include <sstream>

#include <armsim/core/errors.h>
#include <armsim/core/text.h>
#include <armsim/report/metric_table.h>

namespace armsim {
namespace {

using nlohmann::json;

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(); }

// The value under a dotted key ("step_time_us.median"), or null when any step is missing or not
// an object: the same nesting as summary_json's.
const json* find_dotted(const json& j, const std::string& key) {
  const json* at = &j;
  std::stringstream parts(key);
  for (std::string part; std::getline(parts, part, '.');) {
    if (!at->is_object()) return nullptr;
    const auto it = at->find(part);
    if (it == at->end()) return nullptr;
    at = &*it;
  }
  return at;
}

void set_dotted(json& j, const std::string& key, json value) {
  j[json::json_pointer("/" + replace_all(key, ".", "/"))] = std::move(value);
}

double number_at(const json& j, const std::string& key) {
  const json* v = find_dotted(j, key);
  return v && v->is_number() ? v->get<double>() : NAN;
}

double metric(const BenchRun& r, const std::string& key) {
  const auto it = r.metrics.find(key);
  return it == r.metrics.end() ? NAN : it->second;
}

const MetricColumn* column_of(const std::string& key) {
  for (const MetricColumn& c : metric_columns())
    if (c.key == key) return &c;
  return nullptr;
}

std::string shown(double v, const char* format) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("n/a");
}

// Table cells: a reason may hold a '|'.
std::string cell(const std::string& text) { return replace_all(replace_all(text, "|", "\\|"), "\n", " "); }

// The rows bench.md and compare.md show beyond the metric table's, with their formats.
struct ExtraRow {
  std::string key, label, format;
};
const std::vector<ExtraRow>& extra_rows() {
  static const std::vector<ExtraRow> rows = {
      {"peak_rss_mib", "Peak memory of the run's process (MiB)", "{:.1f}"},
      {"wall_s", "Wall clock of the run's process (s)", "{:.2f}"},
  };
  return rows;
}
double extra_value(const BenchRun& r, const std::string& key) {
  const double v = key == "peak_rss_mib" ? r.peak_rss_mib : r.wall_s;
  return v > 0 ? v : NAN;
}

std::string change_text(const MetricChange& c) {
  if (std::isnan(c.change_pct)) return "n/a";
  if (std::isinf(c.change_pct)) return c.change_pct > 0 ? "+inf %" : "-inf %";
  return fmt::format("{:+.1f} %", c.change_pct);
}

std::string bench_facts(const Bench& b) {
  return fmt::format("revision {}, {}, {} ({}, {} cores), {} jobs", b.revision.empty() ? "unknown" : b.revision,
                     b.date.empty() ? "undated" : b.date, b.host.empty() ? "unknown host" : b.host,
                     b.cpu.empty() ? "cpu unknown" : b.cpu, b.cores, b.jobs);
}

// Checked reads for bench_from_json: each names the file and the field.
[[noreturn]] void malformed(const std::string& file, const std::string& field, const std::string& what) {
  throw InputError(fmt::format("{}: {}: {}", file, field, what));
}
std::string string_field(const json& j, const std::string& key, const std::string& file, const std::string& where,
                         bool required) {
  const auto it = j.find(key);
  if (it == j.end() || (it->is_null() && !required)) {
    if (required) malformed(file, where + key, "missing (expected a string)");
    return "";
  }
  if (!it->is_string()) malformed(file, where + key, fmt::format("expected a string (got {})", it->dump()));
  return it->get<std::string>();
}
double number_field(const json& j, const std::string& key, const std::string& file, const std::string& where) {
  const json* v = find_dotted(j, key);
  if (!v || v->is_null()) return NAN;  // an older bench may not have every metric
  if (!v->is_number()) malformed(file, where + key, fmt::format("expected a number or null (got {})", v->dump()));
  return v->get<double>();
}

}  // namespace

const std::vector<std::string>& bench_tracking_keys() {
  static const std::vector<std::string> keys = {"transition_time_s",
                                                "mse_after_reach_mm2",
                                                "rmse_after_reach_mm",
                                                "max_error_after_reach_mm",
                                                "mse_path_distance_after_reach_mm2",
                                                "rms_velocity_error_after_reach_mm_s"};
  return keys;
}

BenchRun bench_run_from_summary(const json& summary) {
  BenchRun r;
  r.scene = summary.value("scene", "");
  r.controller = summary.value("controller", "");
  r.complete = summary.value("complete", false);
  if (!r.complete) {
    const auto it = summary.find("incomplete_reason");
    r.failure = it != summary.end() && it->is_string() ? it->get<std::string>() : "incomplete";
  }
  for (const MetricColumn& c : metric_columns()) r.metrics[c.key] = number_at(summary, c.key);
  const double ts = number_at(summary, "sample_time_s");
  r.sample_time_s = std::isfinite(ts) ? ts : 0;
  return r;
}

double fraction_of_sample_time(const BenchRun& run, const std::string& statistic) {
  const double us = metric(run, "step_time_us." + statistic);
  return run.sample_time_s > 0 ? us / (run.sample_time_s * 1e6) : NAN;
}

json bench_json(const Bench& b) {
  json j;
  j["format"] = "armsim bench 1";
  j["revision"] = b.revision.empty() ? json() : json(b.revision);
  j["date"] = b.date;
  j["host"] = {{"name", b.host}, {"cpu", b.cpu}, {"cores", b.cores}};
  j["jobs"] = b.jobs;
  j["duration_s"] = b.duration_s > 0 ? json(b.duration_s) : json();  // null: each scene's own
  j["overrides"] = b.overrides;
  j["runs"] = json::array();
  for (const BenchRun& r : b.runs) {
    json run;
    run["scene"] = r.scene;
    run["controller"] = r.controller;
    run["complete"] = r.complete;
    run["failure"] = r.complete ? json() : json(r.failure);
    for (const MetricColumn& c : metric_columns()) set_dotted(run, c.key, number_or_null(metric(r, c.key)));
    run["sample_time_s"] = r.sample_time_s > 0 ? json(r.sample_time_s) : json();
    for (const char* s : {"median", "p99", "max"})
      run["compute_fraction_of_sample_time"][s] = number_or_null(fraction_of_sample_time(r, s));
    for (const ExtraRow& e : extra_rows()) run[e.key] = number_or_null(extra_value(r, e.key));
    j["runs"].push_back(std::move(run));
  }
  return j;
}

Bench bench_from_json(const json& j, const std::string& file) {
  if (!j.is_object()) malformed(file, "(top level)", "expected an object with a 'runs' array (a bench.json of armsim bench)");
  Bench b;
  b.revision = string_field(j, "revision", file, "", false);
  b.date = string_field(j, "date", file, "", false);
  if (const auto host = j.find("host"); host != j.end() && host->is_object()) {
    b.host = string_field(*host, "name", file, "host.", false);
    b.cpu = string_field(*host, "cpu", file, "host.", false);
    if (const auto cores = host->find("cores"); cores != host->end() && cores->is_number_unsigned()) b.cores = cores->get<unsigned>();
  }
  if (const auto jobs = j.find("jobs"); jobs != j.end() && jobs->is_number_unsigned()) b.jobs = jobs->get<std::size_t>();
  const double duration = number_field(j, "duration_s", file, "");
  b.duration_s = std::isfinite(duration) ? duration : -1;
  const auto runs = j.find("runs");
  if (runs == j.end() || !runs->is_array()) malformed(file, "runs", "missing or not an array");
  std::set<std::pair<std::string, std::string>> seen;
  for (std::size_t i = 0; i < runs->size(); ++i) {
    const json& run = (*runs)[i];
    const std::string where = fmt::format("runs[{}].", i);
    if (!run.is_object()) malformed(file, fmt::format("runs[{}]", i), "expected an object");
    BenchRun r;
    r.scene = string_field(run, "scene", file, where, true);
    r.controller = string_field(run, "controller", file, where, true);
    const auto complete = run.find("complete");
    if (complete == run.end() || !complete->is_boolean()) malformed(file, where + "complete", "missing or not true/false");
    r.complete = complete->get<bool>();
    r.failure = string_field(run, "failure", file, where, false);
    for (const MetricColumn& c : metric_columns()) r.metrics[c.key] = number_field(run, c.key, file, where);
    const double ts = number_field(run, "sample_time_s", file, where);
    r.sample_time_s = std::isfinite(ts) ? ts : 0;
    for (const ExtraRow& e : extra_rows()) {
      const double v = number_field(run, e.key, file, where);
      (e.key == "peak_rss_mib" ? r.peak_rss_mib : r.wall_s) = std::isfinite(v) ? v : 0;
    }
    // Runs are matched by (scene, controller): twice would be ambiguous.
    if (!seen.insert({r.scene, r.controller}).second)
      malformed(file, where + "controller", fmt::format("a second run of '{}' on '{}'", r.controller, r.scene));
    b.runs.push_back(std::move(r));
  }
  return b;
}

Bench read_bench_file(const std::string& file) {
  std::string text;
  try {
    text = read_whole_file(file);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (the old bench of --compare)");
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(fmt::format("{}: not JSON (--compare): {}", file, e.what()));
  }
  return bench_from_json(j, file);
}

std::string bench_markdown(const Bench& b) {
  // Scenes and controllers in the order their runs come.
  std::vector<std::string> scenes, controllers;
  for (const BenchRun& r : b.runs) {
    if (std::find(scenes.begin(), scenes.end(), r.scene) == scenes.end()) scenes.push_back(r.scene);
    if (std::find(controllers.begin(), controllers.end(), r.controller) == controllers.end())
      controllers.push_back(r.controller);
  }
  fmt::memory_buffer buf;
  auto out = std::back_inserter(buf);
  fmt::format_to(out, "## Bench: {} scenes x {} controllers\n\n{}; duration {}{}\n", scenes.size(), controllers.size(),
                 bench_facts(b), b.duration_s > 0 ? fmt::format("{} s", b.duration_s) : "each scene's",
                 b.overrides.empty() ? "" : fmt::format("; --set {}", join_names(b.overrides)));
  for (const std::string& s : scenes) {
    std::vector<const BenchRun*> row(controllers.size(), nullptr);
    for (const BenchRun& r : b.runs)
      if (r.scene == s) row[std::find(controllers.begin(), controllers.end(), r.controller) - controllers.begin()] = &r;
    fmt::format_to(out, "\n### {}\n\n| metric |", s);
    for (const std::string& c : controllers) fmt::format_to(out, " {} |", c);
    fmt::format_to(out, "\n|---|");
    for (size_t i = 0; i < controllers.size(); ++i) fmt::format_to(out, "---:|");
    const auto line = [&](const std::string& label, const std::function<std::string(const BenchRun&)>& value) {
      fmt::format_to(out, "\n| {} |", label);
      for (const BenchRun* r : row) fmt::format_to(out, " {} |", r ? value(*r) : "-");
    };
    line("Completed", [](const BenchRun& r) { return r.complete ? std::string("yes") : std::string("**FAILED**"); });
    for (const MetricColumn& c : metric_columns()) line(c.label, [&](const BenchRun& r) { return display_number(c, metric(r, c.key)); });
    for (const char* stat : {"median", "max"})
      line(fmt::format("Compute per sample / sample time, {} (%)", stat),
           [&](const BenchRun& r) {
             const double pct = 100 * fraction_of_sample_time(r, stat);
             return shown(pct, pct >= 100 ? "{:.0f}" : "{:.3g}");  // no exponent for an overrun
           });
    for (const ExtraRow& e : extra_rows())
      line(e.label, [&](const BenchRun& r) { return shown(extra_value(r, e.key), e.format.c_str()); });
    fmt::format_to(out, "\n");
    for (const BenchRun* r : row)
      if (r && !r->complete) fmt::format_to(out, "\n{} FAILED: {}\n", r->controller, cell(r->failure));
  }
  return fmt::to_string(buf);
}

bool RunComparison::regression() const {
  if (old_complete && !new_complete) return true;
  for (const MetricChange& c : changes)
    if (c.regression) return true;
  return false;
}

bool BenchComparison::regression() const {
  for (const RunComparison& r : runs)
    if (r.regression()) return true;
  return false;
}

BenchComparison compare_benches(const Bench& old_bench, const Bench& new_bench, const BenchThresholds& thresholds) {
  BenchComparison cmp;
  cmp.thresholds = thresholds;
  const auto find_in = [](const Bench& b, const BenchRun& like) -> const BenchRun* {
    for (const BenchRun& r : b.runs)
      if (r.scene == like.scene && r.controller == like.controller) return &r;
    return nullptr;
  };
  const std::vector<std::string>& tracking = bench_tracking_keys();
  for (const BenchRun& now : new_bench.runs) {
    const BenchRun* before = find_in(old_bench, now);
    if (!before) {
      cmp.only_new.emplace_back(now.scene, now.controller);
      continue;
    }
    RunComparison rc{now.scene, now.controller, before->complete, now.complete, {}};
    // Metrics of a run that stopped early cover another stretch of time: shown, never judged.
    const bool judged = before->complete && now.complete;
    const auto compare = [&](const std::string& key, double o, double n, Better better) {
      if ((std::isnan(o) && std::isnan(n)) || o == n) return;
      MetricChange ch;
      ch.key = key;
      ch.old_value = o;
      ch.new_value = n;
      if (std::isnan(o) || std::isnan(n)) ch.change_pct = NAN;
      else if (o == 0) ch.change_pct = n > 0 ? INFINITY : -INFINITY;
      else ch.change_pct = 100 * (n - o) / std::abs(o);
      const bool is_tracking = std::find(tracking.begin(), tracking.end(), key) != tracking.end();
      const bool is_compute = key == kBenchComputeKey;
      if (judged && (is_tracking || is_compute)) {
        const double limit = is_tracking ? thresholds.tracking_pct : thresholds.compute_pct;
        const double worse_pct = better == Better::kLower ? ch.change_pct : -ch.change_pct;
        if (std::isfinite(o) && std::isnan(n)) {
          ch.regression = true;  // e.g. it no longer reaches the path
          ch.why = "no value any more";
        } else if (worse_pct > limit && (!is_compute || std::abs(n - o) > thresholds.compute_floor_us)) {
          ch.regression = true;
          ch.why = is_compute ? fmt::format("slower by more than {} % and {} us", limit, thresholds.compute_floor_us)
                              : fmt::format("worse by more than {} %", limit);
        }
      }
      if (judged && key == kBenchComplianceKey && compliance_of(o) == Compliance::kCompliant &&
          compliance_of(n) == Compliance::kExceeded) {
        ch.regression = true;
        ch.why = "no longer keeps the speed limit";
      }
      rc.changes.push_back(std::move(ch));
    };
    for (const MetricColumn& c : metric_columns()) compare(c.key, metric(*before, c.key), metric(now, c.key), c.better);
    for (const ExtraRow& e : extra_rows()) compare(e.key, extra_value(*before, e.key), extra_value(now, e.key), Better::kLower);
    cmp.runs.push_back(std::move(rc));
  }
  for (const BenchRun& then : old_bench.runs)
    if (!find_in(new_bench, then)) cmp.only_old.emplace_back(then.scene, then.controller);
  return cmp;
}

std::string bench_comparison_markdown(const BenchComparison& cmp, const Bench& old_bench, const Bench& new_bench,
                                      const std::string& old_file) {
  fmt::memory_buffer buf;
  auto out = std::back_inserter(buf);
  fmt::format_to(out, "## Bench comparison: {} -> this bench\n\nold: {}\nnew: {}\n", old_file, bench_facts(old_bench),
                 bench_facts(new_bench));
  if (old_bench.host != new_bench.host || old_bench.cpu != new_bench.cpu)
    fmt::format_to(out, "\nThe two benches ran on different hosts: compute times, memory and wall clock are not comparable.\n");
  fmt::format_to(out,
                 "\nRegression: a tracking metric ({}) worse by more than {} %, the compute per sample (median) slower "
                 "by more than {} % and {} us, a metric with no value any more, a run that no longer keeps the speed limit ({}), or a run "
                 "that no longer completes. The other "
                 "changes are shown, not judged.\n",
                 join_names(bench_tracking_keys()), cmp.thresholds.tracking_pct, cmp.thresholds.compute_pct,
                 cmp.thresholds.compute_floor_us, compliance_rule());
  size_t regressions = 0, unchanged = 0;
  bool any_row = false;
  for (const RunComparison& rc : cmp.runs) {
    if (rc.changes.empty() && rc.old_complete == rc.new_complete) {
      ++unchanged;
      continue;
    }
    if (!any_row) fmt::format_to(out, "\n| scene | controller | metric | old | new | change | verdict |\n|---|---|---|---:|---:|---:|---|\n");
    any_row = true;
    if (rc.old_complete != rc.new_complete) {
      const bool worse = rc.old_complete;
      regressions += worse;
      fmt::format_to(out, "| {} | {} | Completed | {} | {} | | {} |\n", rc.scene, rc.controller, rc.old_complete ? "yes" : "no",
                     rc.new_complete ? "yes" : "no", worse ? "**REGRESSION**: no longer completes" : "");
    }
    for (const MetricChange& ch : rc.changes) {
      std::string label = ch.key, o, n;
      if (const MetricColumn* c = column_of(ch.key)) {
        label = c->label;
        o = display_number(*c, ch.old_value);
        n = display_number(*c, ch.new_value);
      } else {
        for (const ExtraRow& e : extra_rows())
          if (e.key == ch.key) label = e.label, o = shown(ch.old_value, e.format.c_str()), n = shown(ch.new_value, e.format.c_str());
      }
      regressions += ch.regression;
      fmt::format_to(out, "| {} | {} | {} | {} | {} | {} | {} |\n", rc.scene, rc.controller, label, o, n, change_text(ch),
                     ch.regression ? "**REGRESSION**: " + ch.why : "");
    }
  }
  if (!any_row) fmt::format_to(out, "\nNo run changed.\n");
  if (unchanged && any_row) fmt::format_to(out, "\n{} of {} matched runs unchanged in every figure.\n", unchanged, cmp.runs.size());
  const auto list = [&](const char* where, const std::vector<std::pair<std::string, std::string>>& runs) {
    if (runs.empty()) return;
    std::vector<std::string> names;
    for (const auto& [s, c] : runs) names.push_back(s + " / " + c);
    fmt::format_to(out, "\nOnly in {} (not compared): {}\n", where, join_names(names));
  };
  list(fmt::format("the old bench ({})", old_file).c_str(), cmp.only_old);
  list("this bench", cmp.only_new);
  fmt::format_to(out, "\n{}\n",
                 regressions ? fmt::format("**{} regression{}** against {}.", regressions, regressions == 1 ? "" : "s", old_file)
                             : fmt::format("No regression against {} ({} runs compared).", old_file, cmp.runs.size()));
  return fmt::to_string(buf);
}

}  // namespace armsim
