// Saved runs replayed into a video (what `run` and `compare` wrote): no simulation, the same
// frames as the runs' own. What `armsim render RUN_DIR...` and armsim.render_runs() call.
#pragma once

#include <string>
#include <vector>

#include <armsim/render/render.h>

namespace armsim {

// True when `path` is a run directory (it holds summary.json).
bool is_run_directory(const std::string& path);

// Each directory checked (a complete run, all of one scene: the same file, hash and --set
// assignments), the scene loaded again from the file their summary.json names and checked to hash
// as it did then; then `options` (its controllers: the runs') rendered from their series.
// InputError naming the directory and the field otherwise, before anything is written.
VideoResult render_saved_runs(const std::vector<std::string>& run_dirs, VideoOptions options);

}  // namespace armsim
