// `armsim train`: the command line of the training pipeline (src/training/training_pipeline.h).
#include <fmt/format.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include <armsim/training/training_pipeline.h>

namespace armsim {
namespace {

struct TrainCommand {
  std::string scene;
  std::vector<std::string> overrides;  // --set
  TrainOptions options;
};

int command_train(const TrainCommand& c) {
  const Scene scene = load_checked_scene(c.scene, /*check_controllers=*/false, c.overrides);
  const TrainOutcome t = train_and_write(scene, c.options);
  fmt::print("{}weights: {}\n", t.table_text, t.weights_file);
  if (!t.csv_dir.empty())
    fmt::print("figure data: {}/{{training_trajectory,test_predictions,mu_history,table1}}.csv\n", t.csv_dir);
  return 0;
}

}  // namespace

void add_train_commands(CLI::App& app, CommandActions& actions) {
  auto c = std::make_shared<TrainCommand>();
  TrainOptions& o = c->options;
  CLI::App* train = app.add_subcommand(
      "train", "Train the neural plant model off-line (paper sec. 3); prints table 1, writes the weights and figure data");
  train->add_option("scene", c->scene, "Scene file or name (its [training] table sets the data and training)")->required();
  train->add_option("--out,-o", o.out,
                    "Weights file to write (default: the scene's [training] weights). nmpc reads the arm's own file "
                    "beside its model by default, e.g. models/puma560.neural.json");
  train->add_option("--seed", o.seed, "Seed of the split, the initial weights and the operating-point steps (default: the scene's, else 1)")
      ->check(CLI::Range(std::int64_t(0), std::numeric_limits<std::int64_t>::max()));
  train->add_option("--epochs", o.epochs, "Maximum LM epochs per network (default: the scene's, else 200)");
  train->add_option("--excitation", o.excitation, "paper (eq. 13) or operating_point (default: the scene's, else paper)")
      ->check(CLI::IsMember({"paper", "operating_point"}));
  train->add_option("--csv-dir", o.csv_dir, "Directory of the figure data: training_trajectory, test_predictions, mu_history, table1 (.csv, and "
                 "table1.json); without it none is written");
  add_set_option(train, c->overrides);  // e.g. --set training.sample_time_s=0.02
  train->add_flag("--quiet,-q", o.quiet, "No progress on stderr");
  actions[train] = [c] { return command_train(*c); };
}

}  // namespace armsim
