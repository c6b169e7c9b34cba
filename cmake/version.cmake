# Writes OUT, the definitions of sim/model/version.hpp: VERSION (CMake's project version) and the
# commit of SOURCE_DIR ("unknown" outside a git checkout, "-dirty" after uncommitted changes).
# Run at every build (cmake -P), it rewrites OUT only when either changed.
set(commit "unknown")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --short HEAD WORKING_DIRECTORY "${SOURCE_DIR}"
    OUTPUT_VARIABLE head OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE failed ERROR_QUIET)
  if(NOT failed)
    set(commit "${head}")
    execute_process(COMMAND "${GIT_EXECUTABLE}" diff --quiet HEAD -- WORKING_DIRECTORY "${SOURCE_DIR}"
      RESULT_VARIABLE dirty ERROR_QUIET)
    if(dirty)
      set(commit "${commit}-dirty")
    endif()
  endif()
endif()
set(text "// Made by cmake/version.cmake at build time.\n#include <ringjump/sim/model/version.hpp>\n\nnamespace ringjump {\nconst char* version() { return \"${VERSION}\"; }\nconst char* build_commit() { return \"${commit}\"; }\n}  // namespace ringjump\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE "${OUT}" "${text}")
endif()
