// The paper's reproduction stays as it was closed: `armsim run` on both paper scenes with `nmpc`
// and `ctc` writes, byte for byte, the time series of the reference runs (their SHA-256 digests in
// tests/data/paper_series.sha256, taken from the runs of commit 3b7f857). A change that moves any
// number of these series, by one bit, fails here; the other scenes and controllers may change.
#include <gtest/gtest.h>

#include <filesystem>

#include "support.h"

namespace armsim {
namespace {

TEST(Reproduction, PaperScenesGiveTheReferenceSeriesByteForByte) {
  const std::string dir = test::temp_dir("reproduction");
  for (const char* scene : {"rectangle", "circle"})
    for (const char* controller : {"nmpc", "ctc"}) {
      const test::CommandResult r = test::run_armsim(std::string("run ") + scene + " -c " + controller + " -q --out " + dir +
                                                     "/" + scene + "_" + controller);
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
  const test::CommandResult check = test::run_command("cd '" + dir + "' && sha256sum -c '" +
                                                      test::source_path("tests/data/paper_series.sha256") + "' 2>&1");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  // The check can fail: one changed byte is seen.
  test::run_command("cd '" + dir + "/circle_ctc' && sed -i '2s/^0,/1,/' timeseries.csv");
  EXPECT_NE(test::run_command("cd '" + dir + "' && sha256sum -c --quiet '" +
                              test::source_path("tests/data/paper_series.sha256") + "' 2>&1").exit_code, 0);
}

}  // namespace
}  // namespace armsim
