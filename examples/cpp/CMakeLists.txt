# A controller plug-in built against an installed armsim:
#   cmake -S examples/cpp -B build-plugin -DCMAKE_PREFIX_PATH=/usr/local   (armsim's install prefix)
#   cmake --build build-plugin
#   armsim list --plugin build-plugin/libgravity_pd.so
cmake_minimum_required(VERSION 3.25)
project(gravity_pd LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(armsim 0.1 REQUIRED)

# MODULE: a library loaded at run time, never linked into a program. armsim::plugin carries the
# headers and their dependencies only; armsim's own code is the running armsim's.
add_library(gravity_pd MODULE gravity_pd.cc)
target_link_libraries(gravity_pd PRIVATE armsim::plugin)
