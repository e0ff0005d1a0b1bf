cmake_minimum_required(VERSION 3.25)
project(armsim VERSION 0.1.0 LANGUAGES CXX)

# Release unless the user asks otherwise: the benchmarks and the demo assume it.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ARMSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ARMSIM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ARMSIM_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
set(ARMSIM_SANITIZE "" CACHE STRING
  "Sanitizers for the library, the command, the tests and the fuzz targets, e.g. address,undefined")
option(ARMSIM_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
option(ARMSIM_FAST_BUILD "Precompiled headers and unity groups for the test suite (a faster build from scratch)" ON)
option(ARMSIM_BUILD_PYTHON "Build the Python module (pybind11, for Debian's /usr/bin/python3)" ON)

# -Wall -Wextra on everything we compile; -Werror only on request, so a newer compiler's new
# warnings do not break a user's build.
function(armsim_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra $<$<BOOL:${ARMSIM_WERROR}>:-Werror>)
endfunction()

# Unity groups (UNITY_BUILD_MODE GROUP) for a target, with ARMSIM_FAST_BUILD: each argument after
# the folder is one group, the names of its files there, compiled as one translation unit. Files
# whose anonymous namespaces define the same name (helpers, test fixtures) must sit in different
# groups: together they would not compile, or, worse, a call could pick the other file's overload.
# A source in no group is compiled alone.
function(armsim_unity_groups target dir)
  if(NOT ARMSIM_FAST_BUILD)
    return()
  endif()
  set(index 0)
  foreach(group ${ARGN})
    math(EXPR index "${index} + 1")
    separate_arguments(files UNIX_COMMAND "${group}")
    list(TRANSFORM files PREPEND "${dir}/")
    set_source_files_properties(${files} PROPERTIES UNITY_GROUP ${target}_${index})
  endforeach()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
endfunction()

if(ARMSIM_SANITIZE)
  # Everything in this tree is instrumented (MuJoCo and the other system libraries are not).
  # No recovery: a UBSan finding must fail the test that triggers it.
  add_compile_options(-fsanitize=${ARMSIM_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ARMSIM_SANITIZE})
endif()
if(ARMSIM_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ARMSIM_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

include(GNUInstallDirs)
find_package(mujoco REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # header-only: Boost.Math's distributions (the sweep report)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of the scene and arm files (summary.json)
find_package(glfw3 3.3 REQUIRED)  # the live viewer's window; off-screen GL is opened at run time
find_package(tinyxml2 REQUIRED)  # editing MJCF and URDF files (armsim arm import), the parser MuJoCo uses
if(ARMSIM_BUILD_PYTHON)
  # Debian's interpreter, whose python3-numpy and pybind11-dev the module is built and tested
  # with, even when another python3 comes first on PATH (pass -DPython_EXECUTABLE=... for another).
  if(NOT Python_EXECUTABLE)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
  endif()
  find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 REQUIRED CONFIG)
  set(ARMSIM_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where the armsim Python package is installed, relative to the prefix (Debian's site directory for /usr/local)")
else()
  set(ARMSIM_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING "Where the armsim Python package would go")
endif()

# The library, one static target per layer (src/<layer>/, controllers/). A layer names the layers
# it uses (LAYERS, each declared before it, so the graph has no cycles) and links them publicly;
# what its sources use besides goes in PUBLIC / PRIVATE. These declarations are the only record of
# the layering: ARMSIM_LAYERS (armsim::armsim, the install) is built from them, and the CTest
# layers.includes checks every #include of src/ and controllers/ against them (layers.json,
# scripts/check_layers.py). OWNS names external headers (include prefixes) that no other layer or
# front end may include directly. Headers are included as <armsim/<layer>/x.h>: the build tree
# maps include/armsim/<layer> to the source folders, an install puts them under include/armsim/.
# Globbing keeps "add a controller" (or a path kind) to one file plus one registry line.
set(ARMSIM_LAYERS "")
set(ARMSIM_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${ARMSIM_INCLUDE_DIR}/armsim)
function(armsim_layer layer)
  cmake_parse_arguments(ARG "" "" "LAYERS;OWNS;PUBLIC;PRIVATE" ${ARGN})
  foreach(below ${ARG_LAYERS})
    if(NOT below IN_LIST ARMSIM_LAYERS)
      message(FATAL_ERROR "armsim_layer(${layer}): LAYERS ${below} is not a layer declared before it")
    endif()
  endforeach()
  foreach(lib ${ARG_PUBLIC} ${ARG_PRIVATE})
    if(lib MATCHES "^armsim(_|::)")
      message(FATAL_ERROR "armsim_layer(${layer}): name the layers it uses in LAYERS, not ${lib} in PUBLIC/PRIVATE")
    endif()
  endforeach()
  if(layer STREQUAL "controllers")
    set(rel controllers)
  else()
    set(rel src/${layer})
  endif()
  set(dir ${PROJECT_SOURCE_DIR}/${rel})
  file(CREATE_LINK ${dir} ${ARMSIM_INCLUDE_DIR}/armsim/${layer} SYMBOLIC)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${dir}/*.cc)
  add_library(armsim_${layer} STATIC ${sources})
  add_library(armsim::${layer} ALIAS armsim_${layer})
  set_target_properties(armsim_${layer} PROPERTIES OUTPUT_NAME armsim_${layer} EXPORT_NAME ${layer})
  target_include_directories(armsim_${layer} PUBLIC
    $<BUILD_INTERFACE:${ARMSIM_INCLUDE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  list(TRANSFORM ARG_LAYERS PREPEND armsim_ OUTPUT_VARIABLE below_targets)
  target_link_libraries(armsim_${layer} PUBLIC ${below_targets} ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  armsim_warnings(armsim_${layer})
  if(ARMSIM_FUZZ)
    # Coverage instrumentation for the fuzz targets; the command and the tests link it as well
    # (the sanitizer runtime supplies the coverage callbacks), so one tree serves both.
    target_compile_options(armsim_${layer} PRIVATE -fsanitize=fuzzer-no-link)
  endif()
  install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armsim/${layer} FILES_MATCHING PATTERN "*.h")
  armsim_record_unit(layer ${layer} ${rel} "${ARG_LAYERS}" "${ARG_OWNS}")
  set(ARMSIM_LAYERS ${ARMSIM_LAYERS} ${layer} PARENT_SCOPE)
endfunction()
# A front end (a program over armsim::armsim, which may include every layer): recorded for the
# include check only, with the external headers it alone may include.
function(armsim_front_end name rel)
  cmake_parse_arguments(ARG "" "" "OWNS" ${ARGN})
  armsim_record_unit(front_end ${name} ${rel} "" "${ARG_OWNS}")
endfunction()
# One line of layers.json per layer or front end, in declaration order.
function(armsim_record_unit kind name rel layers owns)
  list(TRANSFORM layers REPLACE "(.+)" "\"\\1\"")
  list(TRANSFORM owns REPLACE "(.+)" "\"\\1\"")
  list(JOIN layers ", " layers)
  list(JOIN owns ", " owns)
  set_property(GLOBAL APPEND PROPERTY ARMSIM_LAYER_RECORDS
    "{\"kind\": \"${kind}\", \"name\": \"${name}\", \"dir\": \"${rel}\", \"layers\": [${layers}], \"owns\": [${owns}]}")
endfunction()

armsim_layer(core PUBLIC Threads::Threads PRIVATE fmt::fmt)
# The version and the git revision of this build (armsim --version, summary.json): the revision is
# read at every build, into a header only src/core/version.cc includes.
set(ARMSIM_BUILD_INFO ${PROJECT_BINARY_DIR}/generated/armsim_build_info.h)
add_custom_target(armsim_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${ARMSIM_BUILD_INFO}
          -P ${PROJECT_SOURCE_DIR}/scripts/git_revision.cmake
  BYPRODUCTS ${ARMSIM_BUILD_INFO} VERBATIM)
add_dependencies(armsim_core armsim_build_info)
target_include_directories(armsim_core PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(armsim_core PRIVATE ARMSIM_VERSION="${PROJECT_VERSION}")
armsim_layer(config LAYERS core OWNS toml++ PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus PRIVATE fmt::fmt)
armsim_layer(task LAYERS config PRIVATE fmt::fmt)
armsim_layer(arm LAYERS task PUBLIC mujoco::mujoco PRIVATE fmt::fmt)
# The neural plant model and its training algorithms (Levenberg-Marquardt, off-line and on-line):
# plain Eigen, so a controller that predicts with it needs no scene.
armsim_layer(neural PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
armsim_layer(scene LAYERS arm PRIVATE fmt::fmt OpenSSL::Crypto)
# Small dense convex QPs for the predictive controllers (Debian 12 packages no OSQP or qpOASES).
armsim_layer(optim PUBLIC Eigen3::Eigen)
armsim_layer(controllers LAYERS arm neural optim OWNS nlopt.hpp PRIVATE NLopt::nlopt_cxx fmt::fmt ${CMAKE_DL_LIBS})
armsim_layer(sim LAYERS controllers scene PRIVATE fmt::fmt)
# Training the neural model on the scene's approximate arm (`armsim train`): the controllers need
# only the model it writes, so it sits above them, beside the simulation.
armsim_layer(training LAYERS scene neural PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
armsim_layer(report LAYERS sim OWNS boost PRIVATE nlohmann_json::nlohmann_json fmt::fmt Boost::headers OpenSSL::Crypto)
armsim_layer(render LAYERS report OWNS GLFW EGL GL PRIVATE glfw fmt::fmt Threads::Threads ${CMAKE_DL_LIBS})
# The experiments (compare, league, ...) as library functions with option structs and result
# types: the command and the Python module are adapters over them, so the two behave alike.
armsim_layer(experiment LAYERS render PRIVATE fmt::fmt)
# Bringing a published arm (MJCF, URDF) to armsim's contract and checking an arm alone: it edits
# the XML (tinyxml2) and checks the scene template it writes with the scene loader.
armsim_layer(import LAYERS scene OWNS tinyxml2 PRIVATE tinyxml2::tinyxml2 fmt::fmt)
armsim_front_end(cli src/cli OWNS CLI)
armsim_front_end(python src/python OWNS pybind11)
get_property(records GLOBAL PROPERTY ARMSIM_LAYER_RECORDS)
list(JOIN records ",\n  " records)
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/layers.json CONTENT "[\n  ${records}\n]\n" @ONLY)
# Data lookup (src/core/data_dirs.cc): the source tree for binaries in this build tree, else the
# data installed beside the running binary (PREFIX/BINDIR/armsim -> PREFIX/DATADIR/armsim).
target_compile_definitions(armsim_core PRIVATE ARMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMSIM_BUILD_DIR="${PROJECT_BINARY_DIR}" ARMSIM_INSTALL_BINDIR="${CMAKE_INSTALL_BINDIR}"
  ARMSIM_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}/armsim" ARMSIM_INSTALL_PYTHONDIR="${ARMSIM_PYTHON_INSTALL_DIR}"
  ARMSIM_DEFAULT_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/armsim")
target_link_libraries(armsim_core PRIVATE ${CMAKE_DL_LIBS})

add_library(armsim_lib INTERFACE)
add_library(armsim::armsim ALIAS armsim_lib)
set_target_properties(armsim_lib PROPERTIES EXPORT_NAME armsim)
foreach(layer ${ARMSIM_LAYERS})
  target_link_libraries(armsim_lib INTERFACE armsim_${layer})
endforeach()

# What a controller plug-in links (controllers/plugin.h): the headers and their dependencies,
# none of armsim's code. The plug-in's calls into armsim (the registry, TableReader, the
# kinematics) resolve at load time against the program that loads it, which exports its symbols
# (ENABLE_EXPORTS), so there is one registry, the program's.
add_library(armsim_plugin INTERFACE)
add_library(armsim::plugin ALIAS armsim_plugin)
set_target_properties(armsim_plugin PROPERTIES EXPORT_NAME plugin)
target_include_directories(armsim_plugin INTERFACE
  $<BUILD_INTERFACE:${ARMSIM_INCLUDE_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(armsim_plugin INTERFACE Eigen3::Eigen tomlplusplus::tomlplusplus mujoco::mujoco)

file(GLOB ARMSIM_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cc)
add_executable(armsim ${ARMSIM_CLI_SOURCES})
target_link_libraries(armsim PRIVATE armsim_lib CLI11::CLI11 fmt::fmt)
set_target_properties(armsim PROPERTIES ENABLE_EXPORTS ON)
armsim_warnings(armsim)
# Every command file includes CLI11 (header only), by far the longest part of each under ASan: two
# unity groups, so that the two cores of a small machine each compile one.
armsim_unity_groups(armsim ${PROJECT_SOURCE_DIR}/src/cli
  "arm_commands.cc bench_commands.cc commands.cc main.cc render_commands.cc"
  "league_commands.cc sweep_commands.cc train_commands.cc")

# The plug-in example (examples/cpp/), built here too so the tests load it from the build tree.
add_library(armsim_example_plugin MODULE ${PROJECT_SOURCE_DIR}/examples/cpp/gravity_pd.cc)
set_target_properties(armsim_example_plugin PROPERTIES OUTPUT_NAME gravity_pd)
target_link_libraries(armsim_example_plugin PRIVATE armsim_plugin)
armsim_warnings(armsim_example_plugin)

if(ARMSIM_BUILD_PYTHON)
  # import armsim from the build tree: PYTHONPATH=build/python (the .py files are links to
  # src/python/armsim/, so edits need no rebuild); installed: PREFIX/ARMSIM_PYTHON_INSTALL_DIR.
  set(ARMSIM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/armsim)
  file(MAKE_DIRECTORY ${ARMSIM_PYTHON_DIR})
  file(GLOB ARMSIM_PYTHON_FILES ${PROJECT_SOURCE_DIR}/src/python/armsim/*)
  foreach(f ${ARMSIM_PYTHON_FILES})
    get_filename_component(name ${f} NAME)
    file(CREATE_LINK ${f} ${ARMSIM_PYTHON_DIR}/${name} SYMBOLIC)
  endforeach()
  pybind11_add_module(armsim_python MODULE NO_EXTRAS ${PROJECT_SOURCE_DIR}/src/python/module.cc)  # no LTO: the layers are not LTO objects
  set_target_properties(armsim_python PROPERTIES OUTPUT_NAME _armsim LIBRARY_OUTPUT_DIRECTORY ${ARMSIM_PYTHON_DIR})
  target_link_libraries(armsim_python PRIVATE armsim_lib nlohmann_json::nlohmann_json fmt::fmt)
  armsim_warnings(armsim_python)
  install(TARGETS armsim_python LIBRARY DESTINATION ${ARMSIM_PYTHON_INSTALL_DIR}/armsim)
  install(FILES ${ARMSIM_PYTHON_FILES} DESTINATION ${ARMSIM_PYTHON_INSTALL_DIR}/armsim)
endif()

if(ARMSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  # The tests (tests/*.cc) and their shared helpers (tests/support/: "support.h" and the others
  # are included by name).
  file(GLOB ARMSIM_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*.cc ${PROJECT_SOURCE_DIR}/tests/support/*.cc)
  add_executable(armsim_tests ${ARMSIM_TEST_SOURCES})
  target_include_directories(armsim_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(armsim_tests PRIVATE armsim_lib GTest::gtest GTest::gtest_main fmt::fmt
    nlohmann_json::nlohmann_json)
  target_compile_definitions(armsim_tests PRIVATE
    ARMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ARMSIM_BINARY="$<TARGET_FILE:armsim>"
    ARMSIM_EXAMPLE_PLUGIN="$<TARGET_FILE:armsim_example_plugin>"
    ARMSIM_CONSTRUCTOR_LIBRARY="$<TARGET_FILE:armsim_test_constructor_library>")
  set_target_properties(armsim_tests PROPERTIES ENABLE_EXPORTS ON)  # the tests load plug-ins too
  armsim_warnings(armsim_tests)
  # Build speed (the suite is most of the build, in the release and the ASan tree alike): every
  # test file parses gtest, Eigen, MuJoCo, fmt, nlohmann json and toml++, so these come from one
  # precompiled header, and CMake compiles the files in unity batches of six, so that the headers'
  # inline code is compiled once a batch, not once a file. Two test files in one batch must not
  # define the same name at file scope: CTest unity.names (tests/support/check_unity_names.py)
  # fails on any such pair. test_neural_no_alloc.cc interposes malloc: it is compiled alone.
  if(ARMSIM_FAST_BUILD)
    target_precompile_headers(armsim_tests PRIVATE
      <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <mujoco/mujoco.h> <fmt/format.h>
      <nlohmann/json.hpp> <toml++/toml.h>
      <algorithm> <cmath> <filesystem> <fstream> <functional> <map> <random> <regex> <set>
      <sstream> <string> <vector>)
    set_target_properties(armsim_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
    set_source_files_properties(${PROJECT_SOURCE_DIR}/tests/test_neural_no_alloc.cc PROPERTIES
      SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
  add_test(NAME unity.names COMMAND $<IF:$<BOOL:${Python_EXECUTABLE}>,${Python_EXECUTABLE},/usr/bin/python3>
    ${PROJECT_SOURCE_DIR}/tests/support/check_unity_names.py --self-test ${PROJECT_SOURCE_DIR}/tests)
  # A library whose constructor writes a file: a scene naming it must not run it without consent.
  add_library(armsim_test_constructor_library MODULE ${PROJECT_SOURCE_DIR}/tests/plugins/constructor_writes_file.cc)
  add_dependencies(armsim_tests armsim armsim_example_plugin armsim_test_constructor_library)
  include(GoogleTest)
  gtest_discover_tests(armsim_tests WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60)
  add_subdirectory(tests/slurm)
  add_test(NAME install_relocated COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/relocated.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install_relocated PROPERTIES LABELS install TIMEOUT 120)
  if(ARMSIM_BUILD_PYTHON)
    # The pytest suite, one CTest per file, on the interpreter the module was built for.
    file(GLOB ARMSIM_PYTEST_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
    foreach(f ${ARMSIM_PYTEST_FILES})
      get_filename_component(stem ${f} NAME_WE)
      add_test(NAME python.${stem} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${f}
        WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
      set_tests_properties(python.${stem} PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT
        "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ARMSIM_BINARY=$<TARGET_FILE:armsim>;ARMSIM_EXAMPLE_PLUGIN=$<TARGET_FILE:armsim_example_plugin>;PYTHONDONTWRITEBYTECODE=1")
    endforeach()
  endif()
  add_test(NAME install_plugin_example COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/plugin_example.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install_plugin_example PROPERTIES LABELS install TIMEOUT 300)
endif()

if(ARMSIM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB ARMSIM_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/benchmarks/*.cc)
  foreach(src ${ARMSIM_BENCH_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    add_executable(bench_${stem} ${src})
    target_link_libraries(bench_${stem} PRIVATE armsim_lib benchmark::benchmark fmt::fmt)
    target_compile_definitions(bench_${stem} PRIVATE ARMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    armsim_warnings(bench_${stem})
  endforeach()
endif()

if(ARMSIM_BUILD_TESTS OR ARMSIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(ARMSIM_BUILD_TESTS)
  # The layering declared above (layers.json) against every #include of src/ and controllers/,
  # and the checker failing on planted bad includes. Standard-library Python, no build needed.
  if(NOT ARMSIM_BUILD_PYTHON)
    find_package(Python 3 REQUIRED COMPONENTS Interpreter)
  endif()
  add_test(NAME layers.includes COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
    ${PROJECT_BINARY_DIR}/layers.json ${PROJECT_SOURCE_DIR})
  add_test(NAME layers.planted COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/layers/planted_includes.py
    ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_BINARY_DIR}/layers.json ${PROJECT_SOURCE_DIR})
  set_tests_properties(layers.includes layers.planted PROPERTIES LABELS layers TIMEOUT 60)
  # The installed package keeps them: armsim::controllers alone links without scene or training.
  add_test(NAME install_consumer COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/consumer.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 300)
endif()

# Installation: the command, the library with its headers, the models and an exported CMake package.
install(TARGETS armsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(ARMSIM_LAYER_TARGETS armsim_lib armsim_plugin)
foreach(layer ${ARMSIM_LAYERS})
  list(APPEND ARMSIM_LAYER_TARGETS armsim_${layer})
endforeach()
install(TARGETS ${ARMSIM_LAYER_TARGETS} EXPORT armsimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armsim/models)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armsim/examples)
install(EXPORT armsimTargets NAMESPACE armsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armsim)
# The build tree is a package too (cmake -Darmsim_DIR=BUILD): armsim tried without installing it.
export(EXPORT armsimTargets NAMESPACE armsim:: FILE ${PROJECT_BINARY_DIR}/armsimTargets.cmake)
include(CMakePackageConfigHelpers)
file(WRITE ${PROJECT_BINARY_DIR}/armsimConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(mujoco)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(NLopt PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_dependency(tomlplusplus)
find_dependency(nlohmann_json 3)
find_dependency(fmt)
find_dependency(Threads)
find_dependency(Boost 1.74)
find_dependency(OpenSSL COMPONENTS Crypto)
find_dependency(glfw3 3.3)
find_dependency(tinyxml2)
include("${CMAKE_CURRENT_LIST_DIR}/armsimTargets.cmake")
]=])
configure_package_config_file(${PROJECT_BINARY_DIR}/armsimConfig.cmake.in
  ${PROJECT_BINARY_DIR}/armsimConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armsim)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/armsimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/armsimConfig.cmake ${PROJECT_BINARY_DIR}/armsimConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armsim)
