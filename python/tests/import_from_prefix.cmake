# ctest python.import_from_prefix: installs BUILD_DIR into WORK_DIR and imports
# the module from there with the build tree off the path.
#   cmake -DBUILD_DIR=build -DWORK_DIR=build/python/prefix_test -DPYTHON=/usr/bin/python3 -P python/tests/import_from_prefix.cmake
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR} OUTPUT_QUIET
                COMMAND_ERROR_IS_FATAL ANY)
set(ENV{PYTHONPATH} ${WORK_DIR}/${MODULE_DIR})
# From WORK_DIR: `python -c` puts the working folder first on the path.
execute_process(COMMAND ${PYTHON} -c "import scaratune; print(scaratune.__file__, scaratune.__version__)"
                WORKING_DIRECTORY ${WORK_DIR}
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR NOT out MATCHES "^${WORK_DIR}/${MODULE_DIR}/scaratune")
  message(FATAL_ERROR "the installed module does not import from ${WORK_DIR}/${MODULE_DIR}:\n${out}\n${err}")
endif()
message(STATUS "${out}")
