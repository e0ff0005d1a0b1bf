// The paper's reproduction on one machine: `armsim run` on both paper scenes with `nmpc` and `ctc`
// writes the same bytes every time (the whole time series, the summary's figures). Across
// machines the figures are held to tolerances instead (tests/test_cross_machine.cc,
// tests/README.md): a file made on another machine differs in its last bits.
#include <gtest/gtest.h>

#include "support.h"

namespace armsim {
namespace {

std::string series_of_run(const std::string& scene, const std::string& controller, const std::string& out) {
  const test::CommandResult r = test::run_armsim("run " + scene + " -c " + controller + " -q --out " + out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return test::read_file(out + "/timeseries.csv");
}

TEST(Reproduction, PaperScenesGiveTheSameBytesTwice) {
  const std::string dir = test::temp_dir("reproduction");
  for (const char* scene : {"rectangle", "circle"})
    for (const char* controller : {"nmpc", "ctc"}) {
      const std::string name = std::string(scene) + "_" + controller;
      const std::string first = series_of_run(scene, controller, dir + "/" + name + "_1");
      const std::string second = series_of_run(scene, controller, dir + "/" + name + "_2");
      ASSERT_GT(first.size(), 100000u) << name;
      EXPECT_TRUE(first == second) << name << ": two runs on one machine differ";
    }
}

}  // namespace
}  // namespace armsim
