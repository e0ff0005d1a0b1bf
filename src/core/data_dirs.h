// Where armsim's data (models/, models/scenes/) is looked for, in order.
#pragma once

#include <filesystem>
#include <vector>

namespace armsim {

// $ARMSIM_DATA_DIR if set, the working directory, then the running code's own data. Code inside
// the build tree it was built in (the armsim program, the tests, the Python module of
// build/python/) reads the source tree; any other reads PREFIX/share/armsim of the prefix it is
// installed in (PREFIX/bin/armsim, or the module in PREFIX/PYTHONDIR/armsim/), so a relocated,
// copied or DESTDIR-staged install finds its own data and never the source tree. A program of its
// own linking the library, elsewhere, falls back to the configured prefix's.
std::vector<std::filesystem::path> data_dirs();

}  // namespace armsim
