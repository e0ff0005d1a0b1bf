#include "compare.h"

#include <fmt/format.h>

#include <algorithm>

#include <armsim/core/errors.h>
#include <armsim/core/staging.h>
#include <armsim/core/text.h>
#include <armsim/render/render.h>
#include <armsim/report/comparison.h>
#include <armsim/report/outputs.h>
#include <armsim/report/plots.h>

namespace armsim {

CompareResult run_compare(const Scene& scene, std::vector<std::unique_ptr<SceneStepper>> controllers,
                          const CompareOptions& o) {
  const std::string& prefix = o.option_prefix;
  std::vector<std::string> names;
  for (const std::unique_ptr<SceneStepper>& s : controllers) {
    // Each run gets a sub-directory named after its controller: twice would overwrite.
    if (std::find(names.begin(), names.end(), s->name()) != names.end())
      throw InputError(fmt::format("{}controllers: '{}' is named twice", prefix, s->name()));
    names.push_back(s->name());
  }
  if (names.empty()) throw InputError(fmt::format("{}controllers: give at least one controller name", prefix));
  if (!o.baseline.empty() && std::find(names.begin(), names.end(), o.baseline) == names.end())
    throw InputError(fmt::format("{}baseline {}: not one of {}controllers ({})", prefix, o.baseline, prefix, join_names(names)));
  const double duration = optional_duration(o.duration, prefix + "duration");
  const bool writes = !o.out.empty();
  if (o.video && !writes) throw InputError(fmt::format("{}video: needs {}out", prefix, prefix));
  if (writes && o.figures) find_plot_program();
  // The video replays the runs just made (no second simulation): its options are checked now.
  VideoOptions video;
  video.controllers = names;
  video.out = o.out + "/video.mp4";
  video.duration = duration;
  video.quiet = o.quiet;
  video.frame.layout = parse_layout(o.video_layout);
  if (o.video) validate_video_options(scene, video);
  std::optional<Staged> out;
  if (writes) out.emplace(o.out, Staged::Kind::kDirectory, prefix + "out");

  CompareResult result;
  for (size_t i = 0; i < names.size(); ++i) {
    RunOptions ro;
    ro.duration = duration;
    ro.progress = run_progress(o.progress, scene.name + " / " + names[i], o.quiet);
    result.runs.push_back(run_scene(*controllers[i], scene, ro));
    controllers[i].reset();
    if (out) write_run(result.runs.back(), out->path() + "/" + names[i]);
    if (!result.runs.back().complete) {
      // No table from a partial comparison: the runs done so far, the partial one, and why.
      result.not_run.assign(names.begin() + static_cast<std::ptrdiff_t>(i) + 1, names.end());
      if (out) {
        std::string why = fmt::format("{}: {}\n", names[i], result.runs.back().incomplete_reason);
        for (const std::string& n : result.not_run) why += fmt::format("{}: not run\n", n);
        write_file(out->path() + "/" + kIncompleteName, why);
        out->commit("armsim compare", true);
        result.out = o.out;
      }
      return result;
    }
  }
  if (!out) {
    result.table = comparison_table_markdown(scene, result.runs, o.baseline);
    return result;
  }
  if (o.video) {
    std::vector<RunRecorder> recorders;
    for (const RunResult& r : result.runs)
      recorders.push_back(RunRecorder::from_series(r.series, r.controller + "/timeseries.csv"));
    video.out = out->path() + "/video.mp4";
    render_recordings(scene, recorders, video);
    result.video = o.out + "/video.mp4";
  }
  result.table = write_comparison(scene, result.runs, out->path(), o.figures, &result.figures, o.baseline,
                                  o.video ? "video.mp4" : "");
  out->commit("armsim compare");
  result.out = o.out;
  return result;
}

}  // namespace armsim
