# Writes OUT (app/MpscaveVersion.hpp in the build folder) with the version, the commit (git describe of
# SOURCE) and the build type; rewritten only when its text changes, so that a build after a commit says it.
execute_process(COMMAND git -C "${SOURCE}" describe --always --dirty --abbrev=10
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
if(failed OR NOT commit)
  set(commit "unknown")
endif()
set(text "#pragma once\n#define MPSCAVE_VERSION \"${VERSION}\"\n#define MPSCAVE_COMMIT \"${commit}\"\n#define MPSCAVE_BUILD_TYPE \"${BUILD_TYPE}\"\n")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
