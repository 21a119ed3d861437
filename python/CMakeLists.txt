# The Python module `scaratune` (docs/how-to/python.md), built only when
# pybind11 is found. Debian's interpreter (/usr/bin/python3, with python3-numpy
# and python3-pytest) unless Python3_EXECUTABLE is given: a python3 earlier on
# PATH may be another version without NumPy.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "pybind11 or the Python 3 headers not found: no Python module (scripts/setup installs them)")
  return()
endif()

pybind11_add_module(scaratune_python scaratune_module.cc)
set_target_properties(scaratune_python PROPERTIES OUTPUT_NAME scaratune
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(scaratune_python PRIVATE scaratune::scaratune)
target_compile_options(scaratune_python PRIVATE -Wall -Wextra)

set(SCARATUNE_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the Python module, relative to the prefix (Debian's layout)")
install(TARGETS scaratune_python LIBRARY DESTINATION ${SCARATUNE_PYTHON_INSTALL_DIR})

if(SCARATUNE_BUILD_TESTS)
  # python/tests/, with the module of this build first on the path.
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};SCARATUNE_SOURCE_DIR=${PROJECT_SOURCE_DIR};SCARATUNE_CLI=$<TARGET_FILE:scaratune_cli>;SCARATUNE_FIGURES=off")
  # (no figures, as in the rest of the suite: ../CMakeLists.txt)
  add_test(NAME python.import_from_prefix
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/prefix_test
                   -DMODULE_DIR=${SCARATUNE_PYTHON_INSTALL_DIR} -DPYTHON=${Python3_EXECUTABLE}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/import_from_prefix.cmake)
endif()
