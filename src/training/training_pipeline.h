// `armsim train` (and armsim.train in Python): off-line training of the neural plant model
// (paper sec. 3) on the approximate dynamics driven by eq. (13), writing the weights, the
// paper's table 1 and the data of figs. 3-5 as CSV files.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <armsim/scene/scene.h>

namespace armsim {

struct TrainOptions {
  std::string out;      // weights file; empty: the scene's [training] weights (else InputError)
  std::string csv_dir;  // the figure data (CSV, table1.json); empty: none written
  std::optional<std::int64_t> seed;  // signed, so that -1 is refused rather than wrapped
  std::optional<int> epochs;
  std::string excitation;  // "paper", "operating_point" or empty (the scene's)
  bool quiet = false;      // no progress on stderr
  std::string option_prefix = "--";  // how messages name the options ("--out"; Python: "out")
};

struct TrainOutcome {
  std::string table_text;   // table 1 as `armsim train` prints it
  std::string table_json;   // table1.json's text
  std::string weights_file, csv_dir;
};

// Checks every option and output place, trains, then writes every file or none (staged; SIGINT /
// SIGTERM between epochs stops it, Interrupted). InputError naming the option for bad input.
TrainOutcome train_and_write(const Scene& scene, const TrainOptions& options);

}  // namespace armsim
