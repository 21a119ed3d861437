# cmake -DSOURCE_DIR=... -DOUT=... -P revision.cmake: writes OUT with the
# checkout's short git revision at build time, and only when it changed, so a
# new commit recompiles src/core/version.cc alone and an unchanged one nothing.
execute_process(COMMAND git rev-parse --short HEAD
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE revision
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT revision)
  set(revision "unknown")
endif()
set(text "#define SCARATUNE_GIT_REVISION \"${revision}\"\n")
set(old "")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT old STREQUAL text)
  file(WRITE ${OUT} "${text}")
endif()
