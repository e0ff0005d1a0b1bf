// What a run leaves on disk: timeseries.csv, timing.csv, summary.json, and INCOMPLETE if the run
// ended early. Each file goes through write_file (staging.h): never a truncated file.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include <armsim/sim/simulation.h>
#include <armsim/core/staging.h>

namespace armsim {

nlohmann::json summary_json(const RunResult& r);
// JSON has no NaN: a value that is absent (e.g. no transition) is written as null.
nlohmann::json number_or_null(double v);
// Writes DIR/timeseries.csv, DIR/timing.csv, DIR/summary.json and, for a run that ended early,
// DIR/INCOMPLETE (creating DIR; commands pass a Staged directory). Throws as write_file does.
// Beside each CSV, NAME.columns.csv (columns `column,unit,meaning`): what every column holds.
void write_run(const RunResult& r, const std::string& dir);
// The text of a NAME.columns.csv: one line per column, in the CSV's order.
std::string column_docs_csv(const std::vector<std::string>& columns, const std::vector<ColumnDoc>& docs);
std::string one_line_summary(const RunResult& r);

// A CSV file of numbers with a header line (timeseries.csv, timing.csv) as written by write_run:
// every value read back to the same double. InputError naming the file and line otherwise.
TimeSeries read_series_csv(const std::string& path);

// A run directory read back (what `render` replays): summary.json's scene, its file and hash and
// the --set assignments, so that the very scene can be loaded again, and the time series.
struct SavedRun {
  std::string dir, controller, scene, scene_file, scene_sha256;
  std::vector<std::string> overrides;
  bool complete = true;
  TimeSeries series;
};
SavedRun read_saved_run(const std::string& dir);

}  // namespace armsim
