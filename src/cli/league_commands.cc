// armsim league: the command line of experiment/league.h.
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include <armsim/experiment/league.h>

namespace armsim {
namespace {

// The command line of a league: the library's options, with --controllers as given (a list
// checked by controller_list when not empty).
struct LeagueCli {
  LeagueOptions options;
  std::string controllers;
  bool no_figures = false;
};

int command_league(LeagueCli& c) {
  LeagueOptions& o = c.options;
  if (!c.controllers.empty()) o.controllers = controller_list(c.controllers);
  o.figures = !c.no_figures;
  const LeagueResult r = run_league(o);
  if (r.stop_signal) {
    fmt::print(stderr, "armsim: stopped: {}; runs so far in {} (marked INCOMPLETE)\n", r.stop_reason, o.out);
    return 128 + r.stop_signal;
  }
  const std::string figures =
      r.figure.empty() ? "" : fmt::format("\nfigures: {} and league_pareto.png beside it (and .svg; gnuplot script league.gp)\n", r.figure);
  fmt::print("{}{}", r.table.substr(0, r.table.find("\n### ")), figures);
  if (!r.complete()) {
    fmt::print(stderr, "armsim: run-time failure: some runs did not complete (league.md lists them); outputs in {}\n", o.out);
    return 1;
  }
  return 0;
}

}  // namespace

void add_league_commands(CLI::App& app, CommandActions& actions) {
  auto lc = std::make_shared<LeagueCli>();
  LeagueOptions& lo = lc->options;
  CLI::App* league = app.add_subcommand(
      "league",
      "Run every controller on every shipped scene (or the scenes given) in parallel and rank them per metric;\n"
      "writes OUT/league.md, OUT/league.json, OUT/figures/league_mse.png, league_pareto.png and each run in "
      "OUT/<scene>/<controller>/");
  league->add_option("scenes", lo.scenes, "Scene files or names (default: every shipped scene)");
  league->add_flag("--with-shipped", lo.with_shipped, "Run the shipped scenes as well as those given");
  league->add_option("--controllers", lc->controllers,
                     "Comma-separated controller names (default: every registered one but the open-loop `constant`)");
  league->add_option("--out,-o", lo.out, "Output directory")->required();
  league->add_option("--jobs,-j", lo.jobs, "Runs at once (default: one per core)")->check(CLI::Range(1, 1024));
  add_duration_option(league, lo.duration);
  add_set_option(league, lo.overrides);
  league->add_flag("--quiet,-q", lo.quiet, "No progress on stderr");
  league->add_flag("--no-figures", lc->no_figures, "Do not draw the figure (needs gnuplot)");
  add_plugin_option(league);
  actions[league] = [lc] { return command_league(*lc); };
}

}  // namespace armsim
