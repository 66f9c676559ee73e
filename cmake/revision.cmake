# cmake -DSOURCE=<tree> -DOUTPUT=<header> -DVERSION=<x.y.z> -P revision.cmake: writes the
# program's version and the git revision it was built from ("" outside a git checkout; "-dirty"
# with uncommitted changes) as a header, rewritten only when they change, so that a build
# after a commit says so and an unchanged tree rebuilds nothing.
set(revision "")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${SOURCE}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE}" rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE revision OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE}" status --porcelain --untracked-files=no
                  OUTPUT_VARIABLE changes OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(revision AND changes)
    set(revision "${revision}-dirty")
  endif()
endif()
set(text "#pragma once\n#define SHADELAB_VERSION \"${VERSION}\"\n#define SHADELAB_REVISION \"${revision}\"\n")
if(EXISTS "${OUTPUT}")
  file(READ "${OUTPUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUTPUT}" "${text}")
endif()
