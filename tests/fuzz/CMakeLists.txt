# Fuzz targets of the three readers. Each source defines LLVMFuzzerTestOneInput and is built
#  - always (with the tests) as replay_<target>: a CTest feeds it the seed corpus and every saved
#    regression, so an input that once crashed stays a test in the normal suite;
#  - with ARMSIM_FUZZ (clang) as fuzz_<target>, linked with libFuzzer (scripts/fuzz runs them).
set(ARMSIM_FUZZ_TARGETS scene model neural)
foreach(target ${ARMSIM_FUZZ_TARGETS})
  if(ARMSIM_BUILD_TESTS)
    add_executable(replay_${target} fuzz_${target}.cc replay_main.cc)
    target_link_libraries(replay_${target} PRIVATE armsim_lib)
    target_compile_definitions(replay_${target} PRIVATE ARMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    armsim_warnings(replay_${target})
    add_test(NAME fuzz_replay_${target}
      COMMAND replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
              ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
  endif()
  if(ARMSIM_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE armsim_lib)
    target_compile_definitions(fuzz_${target} PRIVATE ARMSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    armsim_warnings(fuzz_${target})
  endif()
endforeach()
