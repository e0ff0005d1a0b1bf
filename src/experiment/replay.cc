#include "replay.h"

#include <fmt/format.h>

#include <filesystem>

#include <armsim/core/errors.h>
#include <armsim/core/staging.h>
#include <armsim/experiment/inputs.h>
#include <armsim/report/outputs.h>

namespace armsim {

bool is_run_directory(const std::string& path) {
  return std::filesystem::is_regular_file(std::filesystem::path(path) / "summary.json");
}

VideoResult render_saved_runs(const std::vector<std::string>& run_dirs, VideoOptions options) {
  std::vector<SavedRun> runs;
  for (const std::string& dir : run_dirs) {
    check_path_option(dir, "run directory");
    if (!is_run_directory(dir))
      throw InputError(fmt::format("{}: not a run directory (no summary.json): give one scene, or run directories", dir));
    runs.push_back(read_saved_run(dir));
    const SavedRun& r = runs.back();
    if (!r.complete) throw InputError(fmt::format("{}: the run ended early (INCOMPLETE): only complete runs are replayed", dir));
    const SavedRun& first = runs.front();
    if (r.scene_file != first.scene_file || r.scene_sha256 != first.scene_sha256 || r.overrides != first.overrides)
      throw InputError(fmt::format("{}: ran scene {} ({}), not the scene of {} ({}): one video shows one scene", dir,
                                   r.scene, r.scene_file, first.dir, first.scene_file));
  }
  if (runs.empty()) throw InputError("run directories: give at least one");
  const Scene scene = load_checked_scene(runs.front().scene_file, false, runs.front().overrides);
  if (scene.file_sha256 != runs.front().scene_sha256)
    throw InputError(fmt::format("{}/summary.json: field 'scene_sha256': {} has changed since the run", runs.front().dir,
                                 scene.file));
  std::vector<RunRecorder> recorders;
  options.controllers.clear();
  for (const SavedRun& r : runs) {
    options.controllers.push_back(r.controller);
    recorders.push_back(RunRecorder::from_series(r.series, r.dir + "/timeseries.csv"));
  }
  return render_recordings(scene, recorders, options);
}

}  // namespace armsim
