# ctest install.consumer_project: installs BUILD_DIR into WORK_DIR/prefix, then
# configures, builds and runs tests/consumer against that prefix only; checks
# that the installed CLI runs and that the version file refuses 0.1 and 0.3.
#   cmake -DBUILD_DIR=build -DSOURCE_DIR=. -DWORK_DIR=build/consumer_test [-DCOMPILER_LAUNCHER=ccache]
#         [-DCXX_COMPILER=g++] -P tests/consumer/run_consumer_test.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT ${var})
    message(FATAL_ERROR "run_consumer_test.cmake needs -D${var}=...")
  endif()
endforeach()
set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})

function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "failed (${status}): ${ARGV}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(file include/scaratune/study/spec.h bin/scaratune lib/cmake/scaratune/scaratuneConfig.cmake
             lib/cmake/scaratune/scaratuneConfigVersion.cmake)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${prefix}/${file}")
  endif()
endforeach()
run(${prefix}/bin/scaratune validate ${SOURCE_DIR}/studies/paper/methods_step.json)

# Only the prefix: the consumer must not find scaratune's build tree.
set(configure_args -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_BUILD_TYPE=Release)
if(COMPILER_LAUNCHER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER_LAUNCHER=${COMPILER_LAUNCHER})
endif()
if(CXX_COMPILER)
  list(APPEND configure_args -DCMAKE_CXX_COMPILER=${CXX_COMPILER})
endif()
run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build ${configure_args})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
message(STATUS "${last_output}")

# SameMinorVersion: a 0.2.x package satisfies 0.2 only.
foreach(version 0.1 0.3)
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build-${version}
                          ${configure_args} -DSCARATUNE_VERSION_REQUIRED=${version}
                  RESULT_VARIABLE status OUTPUT_QUIET ERROR_VARIABLE err)
  if(status EQUAL 0 OR NOT err MATCHES "scaratune")
    message(FATAL_ERROR "find_package(scaratune ${version}) was accepted by the 0.2 package\n${err}")
  endif()
endforeach()
