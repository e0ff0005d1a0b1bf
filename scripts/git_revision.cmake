# Writes OUT (a C++ header) with the source tree's git revision, "-dirty" when tracked files differ
# from it, or "unknown" outside a git checkout. Run at every build (the armsim_build_info target);
# file(CONFIGURE) rewrites OUT only when the text changes, so only src/core/version.cc recompiles.
#   cmake -DSOURCE_DIR=... -DOUT=... -P scripts/git_revision.cmake
execute_process(COMMAND git -C "${SOURCE_DIR}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE revision OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE status ERROR_QUIET)
if(NOT status EQUAL 0 OR revision STREQUAL "")
  set(revision "unknown")
else()
  execute_process(COMMAND git -C "${SOURCE_DIR}" status --porcelain --untracked-files=no
                  OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT changes STREQUAL "")
    string(APPEND revision "-dirty")
  endif()
endif()
file(CONFIGURE OUTPUT "${OUT}" CONTENT "#define ARMSIM_GIT_REVISION \"${revision}\"\n" @ONLY)
