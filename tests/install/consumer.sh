#!/usr/bin/env bash
# The installed CMake package keeps the layers as CMakeLists.txt declares them: a program linking
# armsim::armsim builds and reads a scene's [training]; one linking only armsim::controllers builds,
# lists the registry and loads the shipped neural weights, and the link interface it gets names
# neither scene, training nor OpenSSL; one linking only armsim::optim solves a QP. The build tree
# itself serves as the package as well (-Darmsim_DIR=BUILD_DIR).   Usage: consumer.sh BUILD_DIR
set -euo pipefail
. "$(dirname "$0")/common.sh" "$1" package
share="$work/prefix/share/armsim"
mkdir "$work/consumer"
cat > "$work/consumer/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.25)
project(consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(armsim REQUIRED)
add_executable(whole whole.cc)
target_link_libraries(whole PRIVATE armsim::armsim)
add_executable(controllers_only controllers_only.cc)
target_link_libraries(controllers_only PRIVATE armsim::controllers)
add_executable(optim_only optim_only.cc)
target_link_libraries(optim_only PRIVATE armsim::optim)
# Every target armsim::controllers brings, through the interfaces of what it links.
set(seen "")
set(todo armsim::controllers)
while(todo)
  list(POP_FRONT todo t)
  string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" t "${t}")
  if(t IN_LIST seen)
    continue()
  endif()
  list(APPEND seen ${t})
  if(TARGET ${t})
    get_target_property(deps ${t} INTERFACE_LINK_LIBRARIES)
    if(deps)
      list(APPEND todo ${deps})
    endif()
  endif()
endwhile()
list(JOIN seen "\n" seen)
file(WRITE ${CMAKE_BINARY_DIR}/controllers_link.txt "${seen}\n")
EOF
cat > "$work/consumer/whole.cc" <<'EOF'
#include <armsim/training/training_data.h>

#include <iostream>

int main(int, char** argv) {
  const armsim::Scene scene = armsim::load_scene(argv[1]);
  std::cout << "training duration " << armsim::read_training_settings(scene).duration << " s\n";
}
EOF
cat > "$work/consumer/controllers_only.cc" <<'EOF'
#include <armsim/controllers/controller.h>
#include <armsim/neural/neural_model.h>

#include <iostream>

int main(int, char** argv) {
  std::cout << armsim::controller_registry().size() << " controllers, nmpc: "
            << armsim::find_controller("nmpc").summary << "\n";
  std::cout << "networks " << armsim::NeuralModel::load(argv[1]).networks() << "\n";
}
EOF
cat > "$work/consumer/optim_only.cc" <<'EOF'
#include <armsim/optim/dense_qp.h>

#include <iostream>

// min 1/2 (x - 1)^2 with x <= 0.5: x = 0.5, the bound's multiplier 0.5.
int main() {
  armsim::DenseQp qp(1, 0);
  qp.g(0) = -1;
  qp.upper(0) = 0.5;
  armsim::DenseQpSolver solver(1, 0);
  Eigen::VectorXd x;
  const armsim::QpResult r = solver.solve(qp, x);
  std::cout << armsim::to_string(r.status) << " x " << x(0) << " mu " << solver.bound_multipliers()(0) << "\n";
}
EOF
cmake -S "$work/consumer" -B "$work/consumer-build" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "a consumer does not configure against the installed package"; }
cmake --build "$work/consumer-build" -j2 > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "the consumer does not build"; }
link="$work/consumer-build/controllers_link.txt"
grep -qx 'armsim::neural' "$link" || { cat "$link"; fail "armsim::controllers does not bring armsim::neural"; }
if grep -E 'armsim::(scene|training|sim)$|OpenSSL' "$link"; then fail "armsim::controllers brings the above"; fi
"$work/consumer-build/whole" "$share/models/scenes/circle.toml" | grep -q '^training duration [0-9]' ||
  fail "the armsim::armsim program does not read the scene's [training]"
out=$("$work/consumer-build/controllers_only" "$share/models/arm3.neural.json") || fail "the armsim::controllers program"
grep -q '^networks 6$' <<< "$out" || { echo "$out"; fail "the armsim::controllers program did not load the arm's six networks"; }
[[ "$("$work/consumer-build/optim_only")" == "solved x 0.5 mu 0.5" ]] || fail "the armsim::optim program did not solve its QP"
# The build tree is a package too: the same consumer against -Darmsim_DIR=BUILD_DIR.
cmake -S "$work/consumer" -B "$work/from-build-tree" -Darmsim_DIR="$(realpath "$build")" > "$work/configure-tree.log" 2>&1 ||
  { cat "$work/configure-tree.log"; fail "a consumer does not configure against the build tree (-Darmsim_DIR=$build)"; }
cmake --build "$work/from-build-tree" -j2 > "$work/build-tree.log" 2>&1 || { cat "$work/build-tree.log"; fail "the consumer does not build against the build tree"; }
out=$("$work/from-build-tree/controllers_only" "$share/models/arm3.neural.json") || fail "the build-tree consumer"
grep -q '^networks 6$' <<< "$out" || { echo "$out"; fail "the build-tree consumer did not load the arm's six networks"; }
echo "an installed consumer links armsim::armsim, armsim::controllers alone without scene, training or OpenSSL, and armsim::optim alone; the build tree serves as the package too"
