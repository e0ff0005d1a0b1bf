// The golden checks that must hold on any machine of our kind (tests/README.md lists each with its
// tolerance and why): the shipped networks, the paper's figures and the shipped table 5 are
// compared with what the documented commands make here, number by number within a tolerance,
// never byte for byte (glibc picks its math kernels by CPU, so the last bits differ from one
// machine to the next). CI runs this suite a second time with GLIBC_TUNABLES set to make glibc
// choose other kernels, standing in for another machine. Each check is shown to fail on a real
// change. Regenerate the shipped files on purpose with scripts/regenerate.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "golden.h"
#include "support.h"

namespace armsim {
namespace {

using test::Tolerance;

nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(test::read_file(path)); }

// ---- The networks: the training pipeline is deterministic and smooth in its inputs. ----------
// Measured: the PUMA's networks retrained on an AMD EPYC (AVX-512) against the shipped file made
// on another CPU differ by at most 1.2e-8 relative (median 5e-13); with glibc's kernels switched
// (GLIBC_TUNABLES) on one machine, by 1.8e-9 at most. 1e-6 keeps a margin of 80; another seed
// moves nearly every weight by far more than that (ShippedWeightChecksCatchAnotherSeed).
constexpr Tolerance kWeightTolerance{1e-6, 1e-12};

// The numbers of a weights file and of its table1.json, apart from what describes the run's
// machine (none today) and the counts, which must be equal.
std::vector<std::string> training_differences(const std::string& made_dir, const std::string& weights,
                                              const std::string& shipped_weights, const std::string& shipped_table) {
  const auto rule = [](const std::string& pointer) -> std::optional<Tolerance> {
    // Epoch counts and sample counts are integers: equal, or the training took another path.
    if (pointer.find("epoch") != std::string::npos || pointer.find("/samples/") != std::string::npos) return Tolerance{};
    return kWeightTolerance;
  };
  auto out = test::json_differences(read_json(shipped_weights), read_json(made_dir + "/" + weights), rule);
  if (!shipped_table.empty())
    for (auto& d : test::json_differences(read_json(shipped_table), read_json(made_dir + "/table1.json"), rule))
      out.push_back("table1.json" + d);
  return out;
}

struct Training {
  const char* scene;
  const char* extra;  // the documented command's other options
  const char* weights;
  const char* table;  // the shipped table1.json beside them
};
// docs/neural.md's commands (scripts/regenerate runs the same).
const Training kPaperArm{"circle", "--excitation operating_point", "models/arm3.neural.json",
                         "models/training/operating_point/table1.json"};
const Training kPaperExcitation{"circle", "", "models/training/paper/weights.json", "models/training/paper/table1.json"};
const Training kOtherArms[] = {{"puma_circle", "", "models/puma560.neural.json", "models/training/puma560/table1.json"},
                               {"planar_circle", "", "models/planar2.neural.json", "models/training/planar2/table1.json"}};

std::vector<std::string> retrain_and_compare(const Training& t, int seed, const std::string& dir) {
  const std::string command = fmt::format("train {} {} --seed {} --out {}/w.json --csv-dir {} -q",
                                          test::source_path(std::string("models/scenes/") + t.scene + ".toml"), t.extra,
                                          seed, dir, dir);
  const test::CommandResult r = test::run_armsim(command);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (r.exit_code != 0) return {"train failed"};
  return training_differences(dir, "w.json", test::source_path(t.weights), test::source_path(t.table));
}

TEST(CrossMachine, PaperArmShippedWeightsAreWhatTheDocumentedCommandsMake) {
  for (const Training& t : {kPaperArm, kPaperExcitation}) {
    const auto differences = retrain_and_compare(t, 1, test::temp_dir(t.scene + std::string(t.extra).substr(0, 4)));
    EXPECT_TRUE(differences.empty()) << t.weights << " is stale (regenerate with scripts/regenerate weights):\n"
                                     << test::joined(differences);
  }
}

// A minute under AddressSanitizer: the release stage runs it (scripts/sanitize-test).
TEST(CrossMachine, OtherArmsShippedWeightsAreWhatTheDocumentedCommandsMake) {
  for (const Training& t : kOtherArms) {
    const auto differences = retrain_and_compare(t, 1, test::temp_dir(t.scene));
    EXPECT_TRUE(differences.empty()) << t.weights << " is stale (regenerate with scripts/regenerate weights):\n"
                                     << test::joined(differences);
  }
}

// The 20 ms networks (for nmpc-rti): the same commands at that rate (docs/neural.md).
const Training kTwentyMilliseconds[] = {
    {"circle", "--excitation operating_point --set training.sample_time_s=0.02", "models/arm3.20ms.neural.json",
     "models/training/arm3.20ms/table1.json"},
    {"planar_circle", "--excitation operating_point --set training.sample_time_s=0.02", "models/planar2.20ms.neural.json",
     "models/training/planar2.20ms/table1.json"},
    {"puma_circle", "--excitation operating_point --set training.sample_time_s=0.02", "models/puma560.20ms.neural.json",
     "models/training/puma560.20ms/table1.json"}};

TEST(CrossMachine, TwentyMillisecondShippedWeightsAreWhatTheDocumentedCommandsMake) {
  for (const Training& t : kTwentyMilliseconds) {
    const auto differences = retrain_and_compare(t, 1, test::temp_dir(t.scene + std::string("20ms")));
    EXPECT_TRUE(differences.empty()) << t.weights << " is stale (regenerate with scripts/regenerate weights):\n"
                                     << test::joined(differences);
  }
}

// Every shipped network records the rate it serves and the arm file it was trained on, the hash
// checked against sha256sum's of the shipped arm file.
TEST(CrossMachine, ShippedWeightsRecordTheirRateAndArm) {
  struct Shipped {
    const char* weights;
    const char* arm;
    double sample_time_s;
  };
  for (const Shipped& s : {Shipped{"models/arm3.neural.json", "arm3.xml", 0.2},
                           Shipped{"models/training/paper/weights.json", "arm3.xml", 0.2},
                           Shipped{"models/puma560.neural.json", "puma560.xml", 0.05},
                           Shipped{"models/planar2.neural.json", "planar2.xml", 0.2},
                           Shipped{"models/arm3.20ms.neural.json", "arm3.xml", 0.02},
                           Shipped{"models/puma560.20ms.neural.json", "puma560.xml", 0.02},
                           Shipped{"models/planar2.20ms.neural.json", "planar2.xml", 0.02}}) {
    const nlohmann::json doc = read_json(test::source_path(s.weights));
    const test::CommandResult sum = test::run_command("sha256sum " + test::source_path(std::string("models/") + s.arm));
    ASSERT_EQ(sum.exit_code, 0) << sum.output;
    EXPECT_EQ(doc.value("sample_time_s", 0.0), s.sample_time_s) << s.weights;
    EXPECT_EQ(doc.value("arm_file", ""), s.arm) << s.weights;
    EXPECT_EQ(doc.value("arm_sha256", ""), sum.output.substr(0, 64)) << s.weights;
  }
}

// Each shipped scene's nmpc finds networks for its rate and arm (it refuses any other at load).
TEST(CrossMachine, EveryShippedSceneHasNetworksForItsRate) {
  for (const char* scene : {"rectangle", "circle", "figure8", "helix", "pick_place", "spline", "trajectory",
                            "planar_circle", "puma_circle", "puma_rectangle"}) {
    const test::CommandResult r =
        test::run_armsim(fmt::format("run {} -c nmpc --duration 0.001 -q --out {}", scene, test::temp_dir(scene) + "/run"));
    EXPECT_EQ(r.exit_code, 0) << scene << ": " << r.output;
  }
}

TEST(CrossMachine, ShippedWeightChecksCatchAnotherSeed) {
  const auto differences = retrain_and_compare(kPaperArm, 2, test::temp_dir("seed2"));
  EXPECT_GT(differences.size(), 100u) << "another seed's networks passed for the shipped ones";
}

// ---- The paper's scenes: nmpc, ctc and pid against tests/data/paper_figures.json. -------------
// What summary.json says of the machine or its clock, not of the run.
bool describes_the_machine(const std::string& pointer) {
  for (const char* key : {"/armsim", "/wall_time_s", "/scene_file", "/scene_sha256", "/model_sha256", "/parameters",
                          "/step_time_us", "/real_time_factor"})
    if (pointer.rfind(key, 0) == 0) return true;
  return false;
}

// ctc and pid: smooth maps of libm's results. Measured: with glibc's kernels switched
// (GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA) every figure of theirs agrees to 4e-14 relative;
// 1e-9 leaves four decades for another libm; a gain 0.1 % off moves the rectangle's MSE by 4e-3
// (ctc) and 1.5e-3 (pid).
constexpr Tolerance kDeterministic{1e-9, 1e-12};

// The NMPCs decide every 0.2 s by a local solver from the networks' predictions: a change in the
// reference's last bit moves their single-run figures, and the paper's claims are about
// directions and ratios. Measured (scripts/nmpc-spread, tests/README.md): over one-ulp shifts of
// the path, with glibc's other kernels and across this change's refactors, the rectangle's nmpc
// MSE took values 0.302-0.471 mm^2 (largest / smallest 1.56; nmpc-model 1.41), the circle's
// 2.83-2.94 (1.04); the transition time never moved. So the MSE and the transition time are held
// to a band relative to the larger value: 0.5 on the rectangle (ratios 0.5-2), 0.1 on the circle
// (0.9-1.11), and the claims below to their direction.
double nmpc_band(const std::string& scene) { return scene == "rectangle" ? 0.5 : 0.1; }

nlohmann::json strip_machine(const nlohmann::json& j, const std::string& pointer = "") {
  if (!j.is_object()) return j;
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [k, v] : j.items())
    if (!describes_the_machine(pointer + "/" + k)) out[k] = strip_machine(v, pointer + "/" + k);
  return out;
}

// `armsim run` of each scene with each controller, `extra` added to every command line.
nlohmann::json run_paper_scenes(const std::string& dir, const std::vector<std::string>& controllers,
                                const std::string& extra = "") {
  nlohmann::json runs;
  for (const char* scene : {"rectangle", "circle"})
    for (const std::string& c : controllers) {
      const std::string out = fmt::format("{}/{}/{}", dir, scene, c);
      const test::CommandResult r = test::run_armsim(fmt::format("run {} -c {} -q --out {} {}", scene, c, out, extra));
      EXPECT_EQ(r.exit_code, 0) << r.output;
      runs[scene][c] = strip_machine(read_json(out + "/summary.json"));
    }
  return runs;
}

double mse_of(const nlohmann::json& run) { return run["mse_after_reach_mm2"].get<double>(); }
double transition_of(const nlohmann::json& run) { return run["transition_time_s"].get<double>(); }

// Every difference of `runs` from the reference, by the rules above; the claims of table 5 are
// checked on `runs` alone.
std::vector<std::string> paper_figure_differences(const nlohmann::json& reference, const nlohmann::json& runs) {
  std::vector<std::string> out;
  for (const auto& scene_runs : runs.items())
    for (const auto& controller_run : scene_runs.value().items()) {
      const std::string scene = scene_runs.key(), controller = controller_run.key();
      const nlohmann::json& run = controller_run.value();
      const bool nmpc = controller.rfind("nmpc", 0) == 0;
      const auto rule = [&](const std::string& pointer) -> std::optional<Tolerance> {
        if (!nmpc) return kDeterministic;
        if (pointer == "/mse_after_reach_mm2" || pointer == "/transition_time_s") return Tolerance{nmpc_band(scene), 0};
        return std::nullopt;  // the NMPC's other figures: their shape only
      };
      for (const auto& d : test::json_differences(reference[scene][controller], run, rule))
        out.push_back(scene + "/" + controller + d);
    }
  if (!runs.contains("rectangle") || !runs.contains("circle") || !runs["rectangle"].contains("nmpc") ||
      !runs["rectangle"].contains("ctc"))
    return out;
  // Table 5's transition times: the NMPC reaches the path first on both scenes, by the ratio
  // the reference runs give (the paper's: 0.607 and 0.667) within the band.
  for (const char* name : {"rectangle", "circle"}) {
    const double ratio = transition_of(runs[name]["nmpc"]) / transition_of(runs[name]["ctc"]);
    const double ref = transition_of(reference[name]["nmpc"]) / transition_of(reference[name]["ctc"]);
    if (!(ratio < 1)) out.push_back(fmt::format("{}: the NMPC no longer reaches the path first (ratio {:.3f})", name, ratio));
    if (!test::within(ratio, ref, {nmpc_band(name), 0}))
      out.push_back(fmt::format("{}: transition-time ratio nmpc/ctc {:.3f} against {:.3f}", name, ratio, ref));
  }
  const auto& rect = runs["rectangle"];
  const auto& circle = runs["circle"];
  // The circle's MSE: the NMPC tracks far better once the payload is on (the paper's claim holds).
  if (!(mse_of(circle["nmpc"]) < 0.01 * mse_of(circle["ctc"])))
    out.push_back(fmt::format("circle: nmpc MSE {:.4g} is not below 1 % of ctc's {:.4g}", mse_of(circle["nmpc"]),
                              mse_of(circle["ctc"])));
  // The rectangle's MSE: the paper's claim (NMPC ten times better) is refuted here; ctc tracks better.
  if (!(mse_of(rect["nmpc"]) > mse_of(rect["ctc"])))
    out.push_back(fmt::format("rectangle: nmpc MSE {:.4g} is now below ctc's {:.4g}: the refuted claim changed",
                              mse_of(rect["nmpc"]), mse_of(rect["ctc"])));
  return out;
}

const std::vector<std::string> kPaperControllers = {"nmpc", "ctc", "pid"};

TEST(CrossMachine, PaperScenesKeepTheirFiguresAndTable5sClaims) {
  const nlohmann::json reference = read_json(test::source_path("tests/data/paper_figures.json"));
  const nlohmann::json runs = run_paper_scenes(test::temp_dir("runs"), kPaperControllers);
  const auto differences = paper_figure_differences(reference, runs);
  EXPECT_TRUE(differences.empty()) << "the paper's scenes moved (tests/data/paper_figures.json; "
                                      "regenerate on purpose with scripts/regenerate references):\n"
                                   << test::joined(differences);
}

// The rules above must be able to fail: a gain 0.1 % off in ctc and pid, and an NMPC whose
// prediction horizon is one sample longer.
TEST(CrossMachine, PaperFigureChecksCatchARealChange) {
  const nlohmann::json reference = read_json(test::source_path("tests/data/paper_figures.json"));
  const std::string dir = test::temp_dir("changed");
  const nlohmann::json gains = run_paper_scenes(
      dir + "/gains", {"ctc", "pid"}, "--set controllers.ctc.kp=12.012 --set controllers.pid.kp=2002");
  for (const char* scene : {"rectangle", "circle"})
    for (const char* c : {"ctc", "pid"}) {
      nlohmann::json one;
      one[scene][c] = gains[scene][c];
      EXPECT_FALSE(paper_figure_differences(reference, one).empty()) << scene << " " << c << ": a 0.1 % gain passed";
    }
  nlohmann::json horizon = run_paper_scenes(dir + "/horizon", {"nmpc"}, "--set controllers.nmpc.prediction_horizon=6");
  for (const char* scene : {"rectangle", "circle"}) horizon[scene]["ctc"] = reference[scene]["ctc"];
  EXPECT_FALSE(paper_figure_differences(reference, horizon).empty()) << "a longer horizon passed";
}

// ---- renders/table5.md: the shipped table, against what `armsim compare` prints here. ---------
// Rows of compute time and real-time factor describe the machine; they are not compared.
bool timing_row(const std::string& row) { return row.rfind("Compute per sample", 0) == 0 || row.rfind("Real-time", 0) == 0; }

std::vector<std::string> table_differences(const test::MarkdownTable& shipped, const test::MarkdownTable& made) {
  std::vector<std::string> out;
  if (shipped.columns != made.columns || shipped.rows.size() != made.rows.size()) {
    out.push_back(shipped.heading + ": other columns or rows");
    return out;
  }
  const double band = nmpc_band(shipped.heading.find("`rectangle`") != std::string::npos ? "rectangle" : "circle");
  for (size_t r = 0; r < shipped.rows.size(); ++r) {
    const auto& a = shipped.rows[r];
    const auto& b = made.rows[r];
    if (a.size() != b.size() || a[0] != b[0]) {
      out.push_back(fmt::format("{}: row '{}' against '{}'", shipped.heading, b[0], a[0]));
      continue;
    }
    if (timing_row(a[0])) continue;
    // Deterministic columns: equal to their printed precision (two printings of values 1e-9
    // apart differ by at most one unit of the last digit). NMPC columns: the headline rows in
    // the band, the others printed only.
    const bool headline = a[0].rfind("Mean of squared errors", 0) == 0 || a[0].rfind("Transition time", 0) == 0;
    for (size_t c = 1; c < a.size(); ++c) {
      // A ratio column ("nmpc/ctc") and an NMPC's column move with the NMPC.
      const std::string& column = shipped.columns[c];
      const bool nmpc = column.find("nmpc") != std::string::npos;
      const auto x = test::printed_number(a[c]), y = test::printed_number(b[c]);
      if (!x || !y) {
        if (a[c] != b[c]) out.push_back(fmt::format("{} | {} | {}: '{}' against '{}'", shipped.heading, a[0], column, b[c], a[c]));
        continue;
      }
      const Tolerance t = nmpc ? Tolerance{band, x->resolution} : Tolerance{1e-9, x->resolution * 1.000001};
      if ((!nmpc || headline) && !test::within(x->value, y->value, t))
        out.push_back(fmt::format("{} | {} | {}: {} against {}", shipped.heading, a[0], column, b[c], a[c]));
    }
  }
  return out;
}

TEST(CrossMachine, ShippedTable5IsWhatCompareMakes) {
  const std::string dir = test::temp_dir("table5");
  std::string made;
  for (const char* scene : {"rectangle", "circle"}) {
    const test::CommandResult r = test::run_armsim(
        fmt::format("compare {} --controllers nmpc,ctc,nmpc-model --no-figures -q --out {}/{}", scene, dir, scene));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    made += test::read_file(fmt::format("{}/{}/comparison.md", dir, scene));
  }
  const auto shipped = test::markdown_tables(test::read_file(test::source_path("renders/table5.md")));
  const auto fresh = test::markdown_tables(made);
  ASSERT_EQ(shipped.size(), 2u);
  ASSERT_EQ(fresh.size(), shipped.size());
  std::vector<std::string> differences;
  for (size_t i = 0; i < shipped.size(); ++i)
    for (const auto& d : table_differences(shipped[i], fresh[i])) differences.push_back(d);
  EXPECT_TRUE(differences.empty()) << "renders/table5.md is stale (regenerate with scripts/regenerate renders):\n"
                                   << test::joined(differences);

  // The comparison can fail: a ctc figure changed by two units of its last printed digit, the
  // circle's NMPC MSE by 30 %.
  auto doctored = shipped;
  auto& ctc_mse = doctored[0].rows[0][2];
  const auto value = test::printed_number(ctc_mse);
  ASSERT_TRUE(value);
  ctc_mse = fmt::format("{:.4g}", value->value + 2 * value->resolution);
  EXPECT_EQ(table_differences(doctored[0], fresh[0]).size(), 1u) << ctc_mse;
  doctored = shipped;
  doctored[1].rows[0][1] = fmt::format("{:.4g}", test::printed_number(doctored[1].rows[0][1])->value * 1.3);
  EXPECT_EQ(table_differences(doctored[1], fresh[1]).size(), 1u);
}

}  // namespace
}  // namespace armsim
