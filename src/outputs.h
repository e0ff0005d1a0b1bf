// What a run leaves on disk: timeseries.csv, timing.csv, summary.json. Files are written to a
// temporary name and renamed, so an interrupted run never leaves a truncated file behind.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "simulation.h"

namespace armsim {

nlohmann::json summary_json(const RunResult& r);
// Writes DIR/timeseries.csv, DIR/timing.csv and DIR/summary.json (creating DIR); throws
// InputError if DIR cannot be created or written.
void write_run(const RunResult& r, const std::string& dir);
// Writes `text` to `path` atomically (temporary file + rename).
void write_text_file(const std::string& path, const std::string& text);
// Creates `dir` (and parents) or throws InputError naming it.
void ensure_directory(const std::string& dir);
std::string one_line_summary(const RunResult& r);

}  // namespace armsim
