#include <armsim/training/training_pipeline.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <list>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include <armsim/core/errors.h>
#include <armsim/core/interrupt.h>
#include <armsim/core/progress.h>
#include <armsim/neural/neural_model.h>
#include <armsim/neural/neural_training.h>
#include <armsim/core/staging.h>
#include <armsim/scene/scene.h>
#include <armsim/training/training_data.h>

namespace armsim {
namespace {
namespace fs = std::filesystem;

// Table 1 of the paper (MSEs in rad^2 and (rad/s)^2, networks q1..q3 then qdot1..qdot3).
constexpr std::array<double, 6> kPaperTrainMse{0.0026, 0.0021, 0.0181, 0.1106, 0.2115, 0.252};
constexpr std::array<double, 6> kPaperTestMse{0.0005, 0.0004, 0.0104, 0.0242, 0.0624, 0.1023};

// Network i of an n-joint model predicts q_{i+1} (i < n) or qdot_{i-n+1}.
std::string state_name(int i, int n) { return i < n ? fmt::format("q{}", i + 1) : fmt::format("qdot{}", i - n + 1); }
const char* state_unit(int i, int n) { return i < n ? "rad^2" : "(rad/s)^2"; }
// Table 1 of the paper is for its 3-joint arm; other arms have no paper column.
std::optional<double> paper_mse(const std::array<double, 6>& column, int i, int n) {
  return n == 3 ? std::optional<double>(column[i]) : std::nullopt;
}
const char* excitation_name(const TrainingSettings& s) {
  return s.excitation == TrainingSettings::Excitation::kPaper ? "paper" : "operating_point";
}

// Writes the weights to the staged file, then reads them back: only a file that loads is renamed into place.
void save_weights(const NeuralModel& model, const Staged& file) {
  try {
    model.save(file.path());
    NeuralModel::load(file.path());
  } catch (const ModelFileError& e) {
    throw std::runtime_error(fmt::format("{}: the weights were not written completely ({})", file.final_path(), e.what()));
  }
}

// CSV text of numbers; 7 significant digits keep the figure data small (the weights are exact).
class Csv {
 public:
  explicit Csv(const std::string& header) { fmt::format_to(std::back_inserter(b_), "{}\n", header); }
  Csv& cell(double v) { return text(fmt::format("{:.7g}", v)); }
  Csv& text(const std::string& s) {
    fmt::format_to(std::back_inserter(b_), "{}{}", first_ ? "" : ",", s);
    first_ = false;
    return *this;
  }
  void end_row() { b_.push_back('\n'), first_ = true; }
  std::string str() const { return fmt::to_string(b_); }

 private:
  fmt::memory_buffer b_;
  bool first_ = true;
};

std::string trajectory_csv(const TrainingTrajectory& tr) {
  const int n = static_cast<int>(tr.volts.rows());
  std::string header = "t";
  for (const char* prefix : {"q", "qd", "v"})
    for (int i = 1; i <= n; ++i) header += fmt::format(",{}{}", prefix, i);
  Csv csv(header + ",ee_x,ee_y,ee_z");
  const Eigen::Index K = tr.volts.cols();
  for (Eigen::Index k = 0; k <= K; ++k) {
    csv.cell(tr.time[k]);
    for (int i = 0; i < 2 * n; ++i) csv.cell(tr.states(i, k));
    // v is held from row k to row k + 1: the last row has none (empty cells).
    for (int i = 0; i < n; ++i) k < K ? csv.cell(tr.volts(i, k)) : csv.text("");
    for (int i = 0; i < 3; ++i) csv.cell(tr.ee(i, k));
    csv.end_row();
  }
  return csv.str();
}

// Fig. 4: each test transition k -> k + 1, at the time of the predicted sample.
std::string test_predictions_csv(const NeuralModel& model, const TransitionData& data, const Eigen::VectorXd& time,
                                 const SampleIndices& test) {
  const int n = model.joints();
  std::string header = "t";
  for (int i = 0; i < 2 * n; ++i)
    header += fmt::format(",{0}_true,{0}_pred", i < n ? fmt::format("q{}", i + 1) : fmt::format("qd{}", i - n + 1));
  Csv csv(header);
  for (const Eigen::Index k : test) {
    const Eigen::VectorXd pred = model.predict(data.x.col(k), data.u.col(k));
    csv.cell(time[k + 1]);
    for (int i = 0; i < 2 * n; ++i) csv.cell(data.x_next(i, k)).cell(pred[i]);
    csv.end_row();
  }
  return csv.str();
}

// Fig. 5: one row per epoch; a network that stopped earlier leaves its cells empty.
std::string mu_history_csv(const OfflineReport& report) {
  std::string header = "epoch";
  std::size_t rows = 0;
  const int n = static_cast<int>(report.networks.size()) / 2;
  for (int i = 0; i < 2 * n; ++i) {
    header += fmt::format(",mu_{0},train_mse_{0},validation_mse_{0}", state_name(i, n));
    rows = std::max(rows, report.networks[i].lm.history.size());
  }
  Csv csv(header);
  for (std::size_t r = 0; r < rows; ++r) {
    csv.cell(static_cast<double>(r));
    for (const NetworkTrainingReport& net : report.networks) {
      if (r < net.lm.history.size()) {
        const LmEpoch& e = net.lm.history[r];
        csv.cell(e.mu).cell(e.train_mse).cell(e.validation_mse);
      } else {
        csv.text("").text("").text("");
      }
    }
    csv.end_row();
  }
  return csv.str();
}

std::string table1_csv(const OfflineReport& report) {
  Csv csv("network,unit,train_mse,validation_mse,test_mse,paper_train_mse,paper_test_mse,epochs,best_epoch,stop");
  const int joints = static_cast<int>(report.networks.size()) / 2;
  auto paper_cell = [&](const std::array<double, 6>& column, int i) {
    const std::optional<double> v = paper_mse(column, i, joints);
    v ? csv.cell(*v) : csv.text("");
  };
  for (int i = 0; i < 2 * joints; ++i) {
    const NetworkTrainingReport& n = report.networks[i];
    csv.text(state_name(i, joints)).text(state_unit(i, joints)).cell(n.train_mse).cell(n.validation_mse).cell(n.test_mse);
    paper_cell(kPaperTrainMse, i);
    paper_cell(kPaperTestMse, i);
    csv.cell(n.lm.history.back().epoch).cell(n.lm.best_epoch);
    csv.text(to_string(n.lm.stop)).end_row();
  }
  return csv.str();
}

// No paths inside: the same seed gives the same files wherever they are written.
nlohmann::ordered_json table1_json(const Scene& scene, const TrainingSettings& s, const OfflineReport& report) {
  nlohmann::ordered_json nets = nlohmann::ordered_json::array();
  const int joints = static_cast<int>(report.networks.size()) / 2;
  auto paper_json = [&](const std::array<double, 6>& column, int i) {
    const std::optional<double> v = paper_mse(column, i, joints);
    return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json();
  };
  for (int i = 0; i < 2 * joints; ++i) {
    const NetworkTrainingReport& n = report.networks[i];
    nets.push_back({{"network", state_name(i, joints)},
                    {"unit", state_unit(i, joints)},
                    {"train_mse", n.train_mse},
                    {"validation_mse", n.validation_mse},
                    {"test_mse", n.test_mse},
                    {"paper_train_mse", paper_json(kPaperTrainMse, i)},
                    {"paper_test_mse", paper_json(kPaperTestMse, i)},
                    {"epochs", n.lm.history.back().epoch},
                    {"best_epoch", n.lm.best_epoch},
                    {"stop", to_string(n.lm.stop)}});
  }
  return {{"table", fmt::format("paper table 1: one-step mean-squared errors of the {} networks", 2 * joints)},
          {"scene", scene.name},
          {"excitation", excitation_name(s)},
          {"seed", s.seed},
          {"max_epochs", s.max_epochs},
          {"hidden_neurons", s.hidden},
          {"duration_s", s.duration},
          {"sample_time_s", s.sample_time},
          {"samples", {{"train", report.split.train.size()},
                       {"validation", report.split.validation.size()},
                       {"test", report.split.test.size()}}},
          {"networks", nets}};
}

std::string table1_text(const OfflineReport& report) {
  std::string t = "Table 1: one-step mean-squared errors (q networks in rad^2, qdot networks in (rad/s)^2)\n";
  t += fmt::format("  {:<6} {:<10} {:>11} {:>11} {:>11}   {:>11} {:>11}  {}\n", "net", "unit", "train", "validation",
                   "test", "paper train", "paper test", "epochs (stop)");
  const int joints = static_cast<int>(report.networks.size()) / 2;
  auto paper_text = [&](const std::array<double, 6>& column, int i) {
    const std::optional<double> v = paper_mse(column, i, joints);
    return v ? fmt::format("{}", *v) : std::string("-");
  };
  for (int i = 0; i < 2 * joints; ++i) {
    const NetworkTrainingReport& n = report.networks[i];
    t += fmt::format("  {:<6} {:<10} {:>11.4g} {:>11.4g} {:>11.4g}   {:>11} {:>11}  {} ({})\n", state_name(i, joints),
                     state_unit(i, joints), n.train_mse, n.validation_mse, n.test_mse, paper_text(kPaperTrainMse, i),
                     paper_text(kPaperTestMse, i), n.lm.history.back().epoch, to_string(n.lm.stop));
  }
  t += fmt::format("  samples: {} train, {} validation, {} test\n", report.split.train.size(),
                   report.split.validation.size(), report.split.test.size());
  return t;
}

}  // namespace

TrainOutcome train_and_write(const Scene& scene, const TrainOptions& o) {
  TrainingSettings settings = read_training_settings(scene);
  if (o.seed) {
    if (*o.seed < 0) throw InputError(fmt::format("{}: must be >= 0 (got {})", o.option_prefix + "seed", *o.seed));
    settings.seed = static_cast<std::uint64_t>(*o.seed);
  }
  if (o.epochs) {
    if (*o.epochs < 1) throw InputError(fmt::format("{}: must be >= 1 (got {})", o.option_prefix + "epochs", *o.epochs));
    settings.max_epochs = *o.epochs;
  }
  if (!o.excitation.empty() && o.excitation != "paper" && o.excitation != "operating_point")
    throw InputError(fmt::format("{}: '{}' is neither paper nor operating_point", o.option_prefix + "excitation", o.excitation));
  if (o.excitation == "paper") settings.excitation = TrainingSettings::Excitation::kPaper;
  if (o.excitation == "operating_point") settings.excitation = TrainingSettings::Excitation::kOperatingPoint;
  const std::string out_option = o.option_prefix + "out", csv_option = o.option_prefix + "csv-dir";
  std::string out = o.out;
  if (out.empty() && !settings.output.empty())
    out = (fs::path(scene.file).parent_path() / settings.output).lexically_normal().string();
  // Never the arm's own weights by default (they reproduce the shipped runs): asked for by name.
  if (out.empty())
    throw InputError(fmt::format("{}: required ({} has no [training] weights; the arm's default file, which nmpc "
                                 "reads, is {})", out_option, scene.file, default_weights_file(scene.model_file)));
  const fs::path out_dir = fs::path(out).parent_path();
  // The figure data (a megabyte for the PUMA) only where asked for: never beside the arm by default.
  const std::string& csv_dir = o.csv_dir;
  const bool with_csv = !csv_dir.empty();
  check_output_file(out, out_option);
  if (with_csv) check_path_option(csv_dir, csv_option);
  if (with_csv && fs::exists(csv_dir) && !fs::is_directory(csv_dir))
    throw InputError(fmt::format("{} {}: exists and is not a directory", csv_option, csv_dir));
  // Every output is staged now (so an unwritable place fails before training) and renamed into
  // place together at the end; a failure or a signal in between leaves none of them.
  Staged weights(out, Staged::Kind::kFile, out_option);
  std::list<Staged> csv;
  auto staged_csv = [&](const char* name) -> std::string {
    return with_csv ? csv.emplace_back(csv_dir + "/" + name, Staged::Kind::kFile, csv_option).path() : "";
  };
  const std::string trajectory_file = staged_csv("training_trajectory.csv"), predictions_file = staged_csv("test_predictions.csv"),
                    mu_file = staged_csv("mu_history.csv"), table_file = staged_csv("table1.csv"),
                    table_json_file = staged_csv("table1.json");

  const TrainingTrajectory traj = generate_training_trajectory(scene, settings);
  const TransitionData data = transitions_from_trajectory(traj.states, traj.volts);
  const int joints = scene.model->nu;
  NeuralModel model(joints, settings.hidden);
  OfflineOptions opts;
  opts.seed = settings.seed;
  opts.lm.max_epochs = settings.max_epochs;
  if (!o.quiet)
    fmt::print(stderr, "Training {} networks of {} neurons on {} transitions ({} s at {} s, {} excitation) of {}\n",
               2 * joints, settings.hidden, data.size(), settings.duration, settings.sample_time, excitation_name(settings),
               scene.name);
  ProgressLine progress;
  opts.progress = [&](int i, const LmEpoch& e) {
    throw_if_interrupted();  // every epoch: SIGINT / SIGTERM stop training, nothing is written
    if (o.quiet) return;
    if (e.epoch == 0 && i > 0) progress.finish();  // the last epoch of the network before
    progress.update(fmt::format("  {:<6} ({}/{}) epoch {:4d}/{}  mu {:8.1e}  train {:10.4g}  validation {:10.4g} {}",
                                state_name(i, joints), i + 1, 2 * joints, e.epoch, settings.max_epochs, e.mu,
                                e.train_mse, e.validation_mse, state_unit(i, joints)));
  };
  const OfflineReport report = train_offline(model, data, opts);
  if (!o.quiet) progress.finish();
  // What a controller checks before it uses them: one network step is one sample of the data.
  model.set_trained_for({settings.sample_time, fs::path(scene.model_file).filename().string(), scene.model_sha256});

  save_weights(model, weights);
  const std::string table_json = table1_json(scene, settings, report).dump(2) + "\n";
  if (with_csv) {
    write_whole_file(trajectory_file, trajectory_csv(traj));
    write_whole_file(predictions_file, test_predictions_csv(model, data, traj.time, report.split.test));
    write_whole_file(mu_file, mu_history_csv(report));
    write_whole_file(table_file, table1_csv(report));
    write_whole_file(table_json_file, table_json);
  }
  throw_if_interrupted();
  weights.commit();
  for (Staged& f : csv) f.commit();
  return TrainOutcome{table1_text(report), table_json, out, csv_dir};
}

}  // namespace armsim
