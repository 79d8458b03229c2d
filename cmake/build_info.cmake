# Writes OUT, the C++ source of sedpack::build_info() (src/sedpack/io/build_info.hpp): the commit
# of the source tree SRC, whether its tracked files differ from that commit, and the compiler and
# flags passed in. Run with `cmake -P` at every build (the `sedpack_build_info_source` target);
# OUT is rewritten only when its text changes, so an unchanged build recompiles nothing.
#
#   cmake -DSRC=<source dir> -DOUT=<file.cpp> -DVERSION=<x.y.z> -DCOMPILER=<id version>
#         -DBUILD_TYPE=<type> -DFLAGS=<flags> -P build_info.cmake
#
# The commit is "unknown" when SRC is not the top of a git work tree (a source archive, or no
# git): a tree inside some other repository must not take that repository's commit.
set(commit "unknown")
set(dirty "false")
find_program(GIT_EXECUTABLE git)
if(GIT_EXECUTABLE)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SRC}" rev-parse --show-toplevel
    OUTPUT_VARIABLE top RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(rc EQUAL 0)
    file(REAL_PATH "${top}" top_real)
    file(REAL_PATH "${SRC}" src_real)
  endif()
  if(rc EQUAL 0 AND top_real STREQUAL src_real)
    execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SRC}" rev-parse HEAD
      OUTPUT_VARIABLE head RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(rc EQUAL 0 AND head MATCHES "^[0-9a-f]+$")
      set(commit "${head}")
      # Tracked files only: build folders and run outputs in the tree are not the source.
      execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SRC}" status --porcelain
        --untracked-files=no
        OUTPUT_VARIABLE changes RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(NOT rc EQUAL 0 OR NOT changes STREQUAL "")
        set(dirty "true")
      endif()
    endif()
  endif()
endif()

# Quotes and backslashes would end the C++ string literals below.
foreach(var VERSION COMPILER BUILD_TYPE FLAGS)
  string(REPLACE "\\" "\\\\" ${var} "${${var}}")
  string(REPLACE "\"" "\\\"" ${var} "${${var}}")
  string(STRIP "${${var}}" ${var})
endforeach()

set(text "// Written by cmake/build_info.cmake at build time: edit that script, not this file.
#include \"sedpack/io/build_info.hpp\"

namespace sedpack {

BuildInfo build_info() {
  return BuildInfo{\"${VERSION}\", \"${commit}\", ${dirty}, \"${COMPILER}\", \"${BUILD_TYPE}\",
                   \"${FLAGS}\"};
}

}  // namespace sedpack
")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
