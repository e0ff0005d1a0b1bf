// compare: several controllers on one scene, one after the other, and the paper's table 5 of
// their runs (report/comparison.h). What `armsim compare` and armsim.compare() both call.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <armsim/experiment/inputs.h>
#include <armsim/scene/scene.h>
#include <armsim/sim/simulation.h>

namespace armsim {

struct CompareOptions {
  std::optional<double> duration;  // s; none: the scene's
  std::string out;                 // output directory; empty: nothing written
  bool figures = true;             // with out: the paper's figures (gnuplot)
  std::string baseline;            // the ratio columns' denominator; empty: the first over the second
  bool video = false;              // with out: OUT/video.mp4 replayed from the runs (ffmpeg)
  std::string video_layout = "side-by-side";
  bool quiet = false;
  RunProgress progress;
  std::string option_prefix = "--";  // inputs.h
};

struct CompareResult {
  // The runs in order. An incomplete run (the plant became unstable, a signal) ends the
  // comparison: it is the last one, and `not_run` names the controllers after it.
  std::vector<RunResult> runs;
  std::vector<std::string> not_run;
  bool complete() const { return not_run.empty() && (runs.empty() || runs.back().complete); }
  std::string table;          // table 5 in Markdown (complete only)
  std::size_t figures = 0;    // figures drawn into OUT/figures
  std::string out, video;     // what was written (empty: nothing); video: OUT/video.mp4 or empty
};

// Runs `controllers` (built beforehand, e.g. by build_controllers, so that a bad table fails
// before anything is written) on `scene`. Every option is checked before the first run. With
// `out`, writes OUT/CONTROLLER/ for each run as it ends and then comparison.md, comparison.json,
// figures/ and report.html; an incomplete comparison keeps its runs and OUT/INCOMPLETE (why,
// and which controllers were not run) and has no table.
CompareResult run_compare(const Scene& scene, std::vector<std::unique_ptr<SceneStepper>> controllers,
                          const CompareOptions& options);

}  // namespace armsim
