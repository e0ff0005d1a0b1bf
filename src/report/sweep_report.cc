#include <armsim/report/sweep_report.h>

#include <boost/math/distributions/students_t.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <stdexcept>

#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/report/metric_table.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {
namespace {

constexpr double kConfidence = 0.95;
constexpr std::size_t kMaxGroups = 12;  // more distinct values than this: bins (numbers) or skipped
constexpr std::size_t kBins = 5;

// What the Markdown shows (all used metrics are in the JSON and the CSV), and what is drawn.
const std::vector<std::string> kMainMetrics = {"mse_after_reach_mm2", "max_error_after_reach_mm", "transition_time_s",
                                               "control_effort_v2s", "fraction_at_voltage_limit",
                                               // compliance with the speed limit (sim/metrics.h: the rule)
                                               "speed_limit_compliant", "max_speed_ratio", "speed_excess_integral_deg",
                                               "max_any_joint_speed_deg_s", "max_any_joint_speed_after_reach_deg_s"};
const std::vector<std::string> kFigureMetrics = {"mse_after_reach_mm2", "max_error_after_reach_mm", "transition_time_s"};
const std::string kGroupMetric = "mse_after_reach_mm2";

struct Stats {
  std::size_t n = 0, missing = 0, failed = 0;
  double mean = NAN, sd = NAN, ci_low = NAN, ci_high = NAN, min = NAN, median = NAN, max = NAN;
};

// Half-width factor of the two-sided interval: the t quantile with n - 1 degrees of freedom.
double t_quantile(std::size_t n) {
  const boost::math::students_t dist(static_cast<double>(n - 1));
  return boost::math::quantile(boost::math::complement(dist, (1 - kConfidence) / 2));
}

Stats describe(std::vector<double> values, std::size_t missing, std::size_t failed) {
  Stats s;
  s.n = values.size(), s.missing = missing, s.failed = failed;
  if (values.empty()) return s;
  // Welford's update: no cancellation when the spread is small against the mean.
  double mean = 0, m2 = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double delta = values[i] - mean;
    mean += delta / static_cast<double>(i + 1);
    m2 += delta * (values[i] - mean);
  }
  s.mean = mean;
  std::sort(values.begin(), values.end());
  s.min = values.front(), s.max = values.back();
  const std::size_t mid = values.size() / 2;
  s.median = values.size() % 2 ? values[mid] : (values[mid - 1] + values[mid]) / 2;
  if (s.n >= 2) {
    s.sd = std::sqrt(m2 / static_cast<double>(s.n - 1));
    const double half = t_quantile(s.n) * s.sd / std::sqrt(static_cast<double>(s.n));
    s.ci_low = mean - half, s.ci_high = mean + half;
  }
  return s;
}

// A missing summary (the run never wrote one) counts as failed, like one that ended early.
bool completed(const nlohmann::json& summary) {
  if (!summary.is_object()) return false;
  const auto it = summary.find("complete");
  return it == summary.end() || (it->is_boolean() && it->get<bool>());
}

// NaN when the run has no value (null or absent).
double metric_value(const nlohmann::json& summary, const MetricColumn& column) {
  const nlohmann::json::json_pointer pointer(metric_json_pointer(column));
  if (!summary.contains(pointer)) return NAN;
  const nlohmann::json& v = summary.at(pointer);
  return v.is_number() ? v.get<double>() : NAN;
}

Stats over_cases(const SweepTable& t, std::size_t controller, const MetricColumn& column, const std::vector<std::size_t>& cases) {
  std::vector<double> values;
  std::size_t missing = 0, failed = 0;
  for (std::size_t c : cases) {
    const nlohmann::json& s = t.summary(c, controller);
    if (!completed(s)) {
      ++failed;
      continue;
    }
    const double v = metric_value(s, column);
    if (std::isfinite(v))
      values.push_back(v);
    else
      ++missing;
  }
  return describe(std::move(values), missing, failed);
}

struct Paired {
  std::size_t a_only = 0, b_only = 0;  // cases where only one of the two has a value
  std::size_t a_wins = 0, b_wins = 0, ties = 0;
  Stats difference;  // of A - B, over the cases where both have a value (n)
};

Paired compare(const SweepTable& t, std::size_t a, std::size_t b, const MetricColumn& column) {
  Paired p;
  std::vector<double> differences;
  for (std::size_t c = 0; c < t.cases; ++c) {
    const nlohmann::json &sa = t.summary(c, a), &sb = t.summary(c, b);
    const double va = completed(sa) ? metric_value(sa, column) : NAN;
    const double vb = completed(sb) ? metric_value(sb, column) : NAN;
    const bool ha = std::isfinite(va), hb = std::isfinite(vb);
    p.a_only += ha && !hb, p.b_only += hb && !ha;
    if (!ha || !hb) continue;
    differences.push_back(va - vb);
    if (va == vb)
      ++p.ties;
    else if ((va < vb) == (column.better == Better::kLower))
      ++p.a_wins;
    else
      ++p.b_wins;
  }
  p.difference = describe(std::move(differences), 0, 0);
  return p;
}

enum class Grouping { kValues, kBins, kSkipped };

struct Group {
  std::string label;
  double x = NAN;            // where it is drawn: the value, or the bin's centre; NaN for text
  double low = NAN, high = NAN;  // bins: the smallest and largest value in the bin
  std::vector<std::size_t> cases;
  std::vector<Stats> stats;  // [controller * metrics + metric]
};

struct Variable {
  std::string name;
  Grouping grouping = Grouping::kValues;
  bool numeric = false;
  std::size_t distinct = 0;
  std::vector<Group> groups;
};

Variable group_cases(const SweepTable& t, std::size_t v) {
  Variable var;
  var.name = t.variables[v];
  const std::size_t nv = t.variables.size();
  std::vector<double> x(t.cases);
  std::vector<std::string> text(t.cases);
  for (std::size_t c = 0; c < t.cases; ++c) x[c] = t.numbers[c * nv + v], text[c] = t.texts[c * nv + v];
  var.numeric = t.cases > 0 && std::all_of(x.begin(), x.end(), [](double d) { return std::isfinite(d); });
  if (var.numeric) {
    std::map<double, Group> by_value;  // ordered by number
    for (std::size_t c = 0; c < t.cases; ++c) {
      Group& g = by_value[x[c]];
      if (g.cases.empty()) g.label = text[c], g.x = x[c];
      g.cases.push_back(c);
    }
    var.distinct = by_value.size();
    if (by_value.size() <= kMaxGroups) {
      for (auto& [value, g] : by_value) var.groups.push_back(std::move(g));
      return var;
    }
    // Quantile bins by rank; equal values go to the bin of their first rank, so that no value is
    // split between two bins (some bins may then hold more cases than others).
    var.grouping = Grouping::kBins;
    std::vector<Group> bins(kBins);
    std::size_t rank = 0;
    for (auto& [value, g] : by_value) {
      Group& bin = bins[rank * kBins / t.cases];
      if (bin.cases.empty()) bin.low = value;  // values come in increasing order
      bin.high = value;
      bin.cases.insert(bin.cases.end(), g.cases.begin(), g.cases.end());
      rank += g.cases.size();
    }
    for (Group& bin : bins) {
      if (bin.cases.empty()) continue;
      bin.label = fmt::format("[{:.4g}, {:.4g}]", bin.low, bin.high);
      bin.x = (bin.low + bin.high) / 2;
      var.groups.push_back(std::move(bin));
    }
    return var;
  }
  std::map<std::string, Group> by_text;  // ordered by text
  for (std::size_t c = 0; c < t.cases; ++c) {
    Group& g = by_text[text[c]];
    g.label = text[c];
    g.cases.push_back(c);
  }
  var.distinct = by_text.size();
  if (by_text.size() > kMaxGroups) {
    var.grouping = Grouping::kSkipped;
    return var;
  }
  for (auto& [label, g] : by_text) var.groups.push_back(std::move(g));
  return var;
}

// Everything the report says, computed once for the JSON, the Markdown, the CSV and the figures.
struct Analysis {
  std::vector<const MetricColumn*> metrics;   // used in the statistics
  std::vector<const MetricColumn*> excluded;  // machine-dependent
  std::vector<Stats> overall;                 // [controller * metrics + metric]
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<Paired> paired;  // [pair * metrics + metric]
  std::vector<Variable> variables;

  std::size_t metric_index(const std::string& key) const {
    for (std::size_t m = 0; m < metrics.size(); ++m)
      if (metrics[m]->key == key) return m;
    throw std::logic_error("sweep report: metric " + key + " is not in the statistics");
  }
};

void check_table(const SweepTable& t) {
  const std::size_t nv = t.variables.size(), nc = t.controllers.size();
  if (t.numbers.size() != t.cases * nv || t.texts.size() != t.cases * nv || t.summaries.size() != t.cases * nc)
    throw std::invalid_argument(fmt::format(
        "sweep report: {} cases x {} variables x {} controllers, but {} numbers, {} texts and {} summaries", t.cases, nv,
        nc, t.numbers.size(), t.texts.size(), t.summaries.size()));
}

Analysis analyse(const SweepTable& t) {
  check_table(t);
  Analysis a;
  // Compute time and the real-time factor measure the machine the sweep ran on (its load, other
  // jobs), not the controller on the case: averaging them over cases means nothing.
  for (const MetricColumn& c : metric_columns()) (c.machine_dependent ? a.excluded : a.metrics).push_back(&c);
  const std::size_t nm = a.metrics.size(), nc = t.controllers.size();
  const auto stats_of = [&](const std::vector<std::size_t>& cases) {
    std::vector<Stats> s;
    for (std::size_t k = 0; k < nc; ++k)
      for (std::size_t m = 0; m < nm; ++m) s.push_back(over_cases(t, k, *a.metrics[m], cases));
    return s;
  };
  std::vector<std::size_t> all(t.cases);
  std::iota(all.begin(), all.end(), std::size_t{0});
  a.overall = stats_of(all);
  for (std::size_t i = 0; i < nc; ++i)
    for (std::size_t j = i + 1; j < nc; ++j) {
      a.pairs.emplace_back(i, j);
      for (std::size_t m = 0; m < nm; ++m) a.paired.push_back(compare(t, i, j, *a.metrics[m]));
    }
  for (std::size_t v = 0; v < t.variables.size(); ++v) {
    Variable var = group_cases(t, v);
    for (Group& g : var.groups) g.stats = stats_of(g.cases);
    a.variables.push_back(std::move(var));
  }
  return a;
}

const char* grouping_name(Grouping g) {
  switch (g) {
    case Grouping::kValues: return "values";
    case Grouping::kBins: return "quantile_bins";
    case Grouping::kSkipped: break;
  }
  return "skipped";
}

double share(std::size_t count, std::size_t n) { return n ? static_cast<double>(count) / static_cast<double>(n) : NAN; }

nlohmann::json stats_json(const Stats& s) {
  return {{"n", s.n},
          {"n_missing", s.missing},
          {"n_failed", s.failed},
          {"mean", number_or_null(s.mean)},
          {"sd", number_or_null(s.sd)},
          {"ci_low", number_or_null(s.ci_low)},
          {"ci_high", number_or_null(s.ci_high)},
          {"min", number_or_null(s.min)},
          {"median", number_or_null(s.median)},
          {"max", number_or_null(s.max)}};
}

// {controller: {metric: stats}}
nlohmann::json per_controller_json(const SweepTable& t, const Analysis& a, const std::vector<Stats>& stats) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t k = 0; k < t.controllers.size(); ++k)
    for (std::size_t m = 0; m < a.metrics.size(); ++m)
      j[t.controllers[k]][a.metrics[m]->key] = stats_json(stats[k * a.metrics.size() + m]);
  return j;
}

nlohmann::json to_json(const SweepTable& t, const Analysis& a) {
  nlohmann::json j;
  j["cases"] = t.cases;
  j["controllers"] = t.controllers;
  j["variables"] = t.variables;
  j["confidence"] = kConfidence;
  j["metrics"] = nlohmann::json::array();
  for (const MetricColumn* c : a.metrics)
    j["metrics"].push_back({{"key", c->key},
                            {"label", c->label},
                            {"better", c->better == Better::kHigher ? "higher" : "lower"},
                            {"display_scale", c->display_scale}});
  j["excluded_metrics"] = nlohmann::json::array();
  for (const MetricColumn* c : a.excluded) j["excluded_metrics"].push_back(c->key);
  j["overall"] = per_controller_json(t, a, a.overall);
  j["paired"] = nlohmann::json::array();
  for (std::size_t p = 0; p < a.pairs.size(); ++p) {
    nlohmann::json pj = {{"a", t.controllers[a.pairs[p].first]}, {"b", t.controllers[a.pairs[p].second]}};
    pj["metrics"] = nlohmann::json::object();
    for (std::size_t m = 0; m < a.metrics.size(); ++m) {
      const Paired& d = a.paired[p * a.metrics.size() + m];
      const std::size_t n = d.difference.n;
      pj["metrics"][a.metrics[m]->key] = {{"n", n},
                                          {"a_only", d.a_only},
                                          {"b_only", d.b_only},
                                          {"mean_difference", number_or_null(d.difference.mean)},
                                          {"ci_low", number_or_null(d.difference.ci_low)},
                                          {"ci_high", number_or_null(d.difference.ci_high)},
                                          {"a_wins_share", number_or_null(share(d.a_wins, n))},
                                          {"b_wins_share", number_or_null(share(d.b_wins, n))},
                                          {"ties_share", number_or_null(share(d.ties, n))}};
    }
    j["paired"].push_back(std::move(pj));
  }
  j["by_variable"] = nlohmann::json::array();
  for (const Variable& v : a.variables) {
    nlohmann::json vj = {{"variable", v.name},
                         {"grouping", grouping_name(v.grouping)},
                         {"numeric", v.numeric},
                         {"distinct_values", v.distinct}};
    vj["groups"] = nlohmann::json::array();
    for (const Group& g : v.groups)
      vj["groups"].push_back({{"label", g.label},
                              {"value", number_or_null(g.x)},
                              {"low", number_or_null(g.low)},
                              {"high", number_or_null(g.high)},
                              {"cases", g.cases.size()},
                              {"statistics", per_controller_json(t, a, g.stats)}});
    j["by_variable"].push_back(std::move(vj));
  }
  return j;
}

std::string shown(const MetricColumn& c, double v) {
  return std::isfinite(v) ? fmt::format(fmt::runtime(c.format), v * c.display_scale) : std::string("n/a");
}

std::string interval(const MetricColumn& c, const Stats& s) {
  return std::isfinite(s.ci_low) ? fmt::format("[{}, {}]", shown(c, s.ci_low), shown(c, s.ci_high)) : std::string();
}

// Whether each controller's mean is the best of its row (ties all bold).
std::vector<bool> best_means(const MetricColumn& c, const std::vector<double>& means) {
  double best = NAN;
  for (double m : means)
    if (std::isfinite(m) && !(c.better == Better::kLower ? best <= m : best >= m)) best = m;
  std::vector<bool> is_best;
  for (double m : means) is_best.push_back(std::isfinite(m) && m == best);
  return is_best;
}

std::string bold_if(bool bold, const std::string& s) { return bold ? "**" + s + "**" : s; }

std::string describe_grouping(const Variable& v) {
  switch (v.grouping) {
    case Grouping::kValues: return fmt::format("{} value{}", v.distinct, v.distinct == 1 ? "" : "s");
    case Grouping::kBins: return fmt::format("{} values, in {} quantile bins", v.distinct, v.groups.size());
    case Grouping::kSkipped: break;
  }
  return fmt::format("{} distinct non-numeric values: not grouped (more than {})", v.distinct, kMaxGroups);
}

// The sweep report's Markdown: the introduction, the statistics over all cases, the paired
// comparisons and the groups of each swept variable, a section a member.
class MarkdownReport {
 public:
  MarkdownReport(const SweepTable& t, const Analysis& a)
      : t_(t), a_(a), nc_(t.controllers.size()), nm_(a.metrics.size()), mse_(a.metric_index(kGroupMetric)) {}

  std::string text() {
    introduction();
    overall();
    paired();
    by_variable();
    return fmt::to_string(b_);
  }

 private:
  template <typename... Args>
  void put(fmt::format_string<Args...> format, Args&&... args) {
    fmt::format_to(std::back_inserter(b_), format, std::forward<Args>(args)...);
  }

  // A table's header: the first column, an optional second, then one column per controller.
  void header(const std::string& first, const std::string& extra = "") {
    put("| {} |{}", first, extra.empty() ? "" : " " + extra + " |");
    for (const std::string& c : t_.controllers) put(" {} |", c);
    put("\n|---|{}", extra.empty() ? "" : "---:|");
    for (std::size_t i = 0; i < nc_; ++i) put("---:|");
    put("\n");
  }

  void introduction() {
    put("## Sweep: {} case{} x {} controller{}\n\n", t_.cases, t_.cases == 1 ? "" : "s", nc_, nc_ == 1 ? "" : "s");
    if (!a_.variables.empty()) {
      put("Swept:\n");
      for (const Variable& v : a_.variables) put("- `{}`: {}\n", v.name, describe_grouping(v));
      put("\n");
    }
    std::vector<std::string> excluded;
    for (const MetricColumn* c : a_.excluded) excluded.push_back(c->key);
    put("Mean ± sample standard deviation over the runs with a value, and the 95 % Student-t interval of the "
        "mean (none for a single value); the best mean per metric in bold. A run without a value (e.g. it "
        "never reached the path) is counted as \"no value\", a run that ended early as failed; neither "
        "enters the figures. Left out of the statistics: the compute-time and real-time-factor metrics ({}), "
        "which measure the machine the sweep ran on rather than the controller. Every other metric is in "
        "report.json and report.csv. Compliance: {}; its row's mean is the share of compliant runs.\n\n",
        join_names(excluded), compliance_rule());
  }

  // Mean, deviation and interval per controller and metric, then median and range.
  void overall() {
    put("### Per controller, over all cases\n\n");
    header("metric");
    put("| runs failed |");
    for (std::size_t k = 0; k < nc_; ++k) put(" {} of {} |", a_.overall[k * nm_ + mse_].failed, t_.cases);
    put("\n");
    for (const std::string& key : kMainMetrics) {
      const std::size_t m = a_.metric_index(key);
      const MetricColumn& c = *a_.metrics[m];
      std::vector<double> means;
      for (std::size_t k = 0; k < nc_; ++k) means.push_back(a_.overall[k * nm_ + m].mean);
      const std::vector<bool> best = best_means(c, means);
      put("| {} |", c.label);
      for (std::size_t k = 0; k < nc_; ++k) {
        const Stats& s = a_.overall[k * nm_ + m];
        std::string cell = bold_if(best[k], shown(c, s.mean));
        if (std::isfinite(s.sd)) cell += " ± " + shown(c, s.sd);
        if (std::isfinite(s.ci_low)) cell += " " + interval(c, s);
        if (s.missing) cell += fmt::format(" ({} no value)", s.missing);
        put(" {} |", cell);
      }
      put("\n");
    }
    put("\nMedian [min, max]:\n\n");
    header("metric");
    for (const std::string& key : kMainMetrics) {
      const std::size_t m = a_.metric_index(key);
      const MetricColumn& c = *a_.metrics[m];
      put("| {} |", c.label);
      for (std::size_t k = 0; k < nc_; ++k) {
        const Stats& s = a_.overall[k * nm_ + m];
        put(" {} |", s.n ? fmt::format("{} [{}, {}]", shown(c, s.median), shown(c, s.min), shown(c, s.max)) : "n/a");
      }
      put("\n");
    }
  }

  void paired() {
    if (a_.pairs.empty()) return;
    put("\n### Paired, case by case\n\nOver the cases where both controllers have a value: the share of "
        "cases each is better (equal values are ties) and the mean difference (first − second) with its 95 "
        "% interval.\n");
    for (std::size_t p = 0; p < a_.pairs.size(); ++p) {
      const std::string &na = t_.controllers[a_.pairs[p].first], &nb = t_.controllers[a_.pairs[p].second];
      put("\n{} vs {}:\n", na, nb);
      for (const std::string& key : kMainMetrics) {
        const std::size_t m = a_.metric_index(key);
        const MetricColumn& c = *a_.metrics[m];
        const Paired& d = a_.paired[p * nm_ + m];
        const std::size_t n = d.difference.n;
        put("- {}: ", c.label);
        if (n == 0)
          put("no case where both have a value");
        else {
          put("{} better in {:.0f} % of {} case{} ({} {:.0f} %, ties {:.0f} %), mean difference {}", na,
              100 * share(d.a_wins, n), n, n == 1 ? "" : "s", nb, 100 * share(d.b_wins, n), 100 * share(d.ties, n),
              shown(c, d.difference.mean));
          if (std::isfinite(d.difference.ci_low)) put(" {}", interval(c, d.difference));
        }
        if (d.a_only || d.b_only)
          put("; a value for {} only in {} case{}, for {} only in {}", na, d.a_only, d.a_only == 1 ? "" : "s", nb,
              d.b_only);
        put("\n");
      }
    }
  }

  // The grouping metric per group of each swept variable.
  void by_variable() {
    const MetricColumn& mc = *a_.metrics[mse_];
    for (const Variable& v : a_.variables) {
      put("\n### By `{}`\n\n", v.name);
      if (v.grouping == Grouping::kSkipped) {
        put("Not grouped: {} distinct non-numeric values (more than {}).\n", v.distinct, kMaxGroups);
        continue;
      }
      put("{}: mean [95 % interval] per group{}.\n\n", mc.label,
          v.grouping == Grouping::kBins ? " (quantile bins of the value: [smallest, largest])" : "");
      header(v.name, "cases");
      for (const Group& g : v.groups) {
        std::vector<double> means;
        for (std::size_t k = 0; k < nc_; ++k) means.push_back(g.stats[k * nm_ + mse_].mean);
        const std::vector<bool> best = best_means(mc, means);
        put("| {} | {} |", g.label, g.cases.size());
        for (std::size_t k = 0; k < nc_; ++k) {
          const Stats& s = g.stats[k * nm_ + mse_];
          std::string cell = bold_if(best[k], shown(mc, s.mean));
          if (std::isfinite(s.ci_low)) cell += " " + interval(mc, s);
          if (s.missing || s.failed) cell += fmt::format(" ({} no value, {} failed)", s.missing, s.failed);
          put(" {} |", cell);
        }
        put("\n");
      }
    }
  }

  const SweepTable& t_;
  const Analysis& a_;
  const std::size_t nc_, nm_, mse_;
  fmt::memory_buffer b_;
};

std::string markdown(const SweepTable& t, const Analysis& a) { return MarkdownReport(t, a).text(); }

// Shortest text that reads back to the same double; empty for no value.
std::string csv_number(double v) { return std::isfinite(v) ? fmt::format("{}", v) : std::string(); }

std::string csv(const SweepTable& t, const Analysis& a) {
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "controller,metric,variable,group,n,n_missing,n_failed,mean,sd,ci_low,ci_high,min,median,max\n");
  const std::size_t nm = a.metrics.size();
  const auto rows = [&](const std::string& variable, const std::string& group, const std::vector<Stats>& stats) {
    for (std::size_t k = 0; k < t.controllers.size(); ++k)
      for (std::size_t m = 0; m < nm; ++m) {
        const Stats& s = stats[k * nm + m];
        fmt::format_to(out, "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_field(t.controllers[k]),
                       csv_field(a.metrics[m]->key), csv_field(variable), csv_field(group), s.n, s.missing, s.failed,
                       csv_number(s.mean), csv_number(s.sd), csv_number(s.ci_low), csv_number(s.ci_high),
                       csv_number(s.min), csv_number(s.median), csv_number(s.max));
      }
  };
  rows("", "", a.overall);  // over all cases: no variable, no group
  for (const Variable& v : a.variables)
    for (const Group& g : v.groups) rows(v.name, g.label, g.stats);
  return fmt::to_string(b);
}

// A file name from a scene key: anything but letters, digits, '.', '-' and '_' becomes '_'.
std::string file_stem(const std::string& s) {
  std::string stem = s;
  for (char& ch : stem)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '.' && ch != '-' && ch != '_') ch = '_';
  return stem;
}

struct Figure {
  std::string stem, data, body;
};

// Mean and interval per controller against the variable; an empty stem when no controller has
// a value in any group (nothing to draw).
Figure figure(const SweepTable& t, const Analysis& a, const Variable& v, std::size_t m) {
  const MetricColumn& c = *a.metrics[m];
  const std::size_t nc = t.controllers.size(), nm = a.metrics.size();
  Figure f;
  f.stem = file_stem(c.key + "_vs_" + v.name);
  const std::string data_file = f.stem + ".dat";
  double lowest = INFINITY, highest = 0, x_low = INFINITY, x_high = -INFINITY;
  std::vector<std::size_t> drawn;  // controllers with at least one point: one data block each
  for (std::size_t k = 0; k < nc; ++k) {
    std::string block;
    for (const Group& g : v.groups) {
      const Stats& s = g.stats[k * nm + m];
      if (s.n == 0) continue;
      // A single value has no interval: its bar collapses onto the point.
      const double mean = s.mean * c.display_scale;
      const double lo = std::isfinite(s.ci_low) ? s.ci_low * c.display_scale : mean;
      const double hi = std::isfinite(s.ci_high) ? s.ci_high * c.display_scale : mean;
      for (double y : {mean, lo, hi})
        if (y > 0) lowest = std::min(lowest, y), highest = std::max(highest, y);
      x_low = std::min(x_low, g.x), x_high = std::max(x_high, g.x);
      block += fmt::format("{} {} {} {} {}\n", g.x, mean, lo, hi, s.n);
    }
    if (block.empty()) continue;
    f.data += fmt::format("{}# {}\n{}", drawn.empty() ? "" : "\n\n", t.controllers[k], block);
    drawn.push_back(k);
  }
  if (drawn.empty()) return {};
  const bool log_y = std::isfinite(lowest) && highest > 100 * lowest;
  // On a log scale a bar reaching zero or below is cut at the bottom of the plot.
  const double bottom = lowest / 2;
  // Controllers side by side around each value, so that their bars do not hide one another.
  const double step = x_high > x_low ? 0.012 * (x_high - x_low) : 0;
  std::string plots;
  for (std::size_t i = 0; i < drawn.size(); ++i) {
    const double dodge = (static_cast<double>(i) - static_cast<double>(drawn.size() - 1) / 2) * step;
    const std::string low = log_y ? fmt::format("($3 > {0:.6g} ? $3 : {0:.6g})", bottom) : std::string("3");
    plots += fmt::format("{}{} index {} using ($1 {:+.4g}):2:{}:4 with yerrorlines lw 1.5 pt 7 ps 0.8 title {}",
                         i ? ", \\\n     " : "", gnuplot_string(data_file), i, dodge, low,
                         gnuplot_string(t.controllers[drawn[i]]));
  }
  const std::string x_label = v.grouping == Grouping::kBins ? v.name + " (quantile bins, drawn at the bin centre)" : v.name;
  f.body = fmt::format(
      "reset\nset title {}\nset xlabel {}\nset ylabel {}\n{}"
      "set key outside right top box\nset grid\nset offsets graph 0.03, graph 0.03, 0, 0\n"
      "plot {}\n",
      gnuplot_string(fmt::format("{}: mean and 95 % interval per controller", c.label)), gnuplot_string(x_label),
      gnuplot_string(c.label + (log_y ? ", log scale" : "")),
      log_y ? fmt::format("set logscale y\nset yrange [{:.6g}:*]\n", bottom) : std::string(), plots);
  return f;
}

}  // namespace

nlohmann::json sweep_statistics(const SweepTable& table) { return to_json(table, analyse(table)); }

std::string sweep_markdown(const SweepTable& table) { return markdown(table, analyse(table)); }

std::vector<std::string> write_sweep_report(const SweepTable& table, const std::string& out_dir, const std::string& gnuplot) {
  const Analysis a = analyse(table);
  write_file(out_dir + "/report.md", markdown(table, a));
  write_file(out_dir + "/report.json", to_json(table, a).dump(2) + "\n");
  write_file(out_dir + "/report.csv", csv(table, a));
  if (gnuplot.empty()) return {};
  const std::string dir = out_dir + "/figures";
  std::string script = gnuplot_script_header("armsim sweep");
  std::vector<std::string> figures;
  for (const Variable& v : a.variables) {
    if (!v.numeric) continue;
    for (const std::string& key : kFigureMetrics) {
      const Figure f = figure(table, a, v, a.metric_index(key));
      if (f.stem.empty()) continue;
      write_file(dir + "/" + f.stem + ".dat", f.data);
      script += gnuplot_figure(f.stem, 1000, 600, f.body);
      for (const std::string& file : figure_files(f.stem)) figures.push_back(file);
    }
  }
  if (figures.empty()) return {};
  write_file(dir + "/sweep.gp", script);
  run_gnuplot_script(gnuplot, dir, "sweep.gp", figures);
  std::vector<std::string> paths;
  for (const std::string& f : figures) paths.push_back((std::filesystem::path(dir) / f).string());
  return paths;
}

}  // namespace armsim
