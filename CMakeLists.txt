cmake_minimum_required(VERSION 3.25)
project(scaratune VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SCARATUNE_BUILD_TESTS "Build the GoogleTest suite" ON)
# Unity build of the library and of the test program: sources compiled in a few
# batches share the parsing of Eigen, Ceres and nlohmann-json and their template
# instantiations, about half the compile time of one file each (docs/development/testing.md).
# OFF for an incremental edit-compile cycle, which then recompiles one file, not its batch.
option(SCARATUNE_UNITY_BUILD "Compile the library's and the tests' sources in batches" ON)
# Hardening builds (scripts/test makes one in build-asan/; docs/development/testing.md).
option(SCARATUNE_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SCARATUNE_BUILD_FUZZERS "Build the libFuzzer targets (clang only; implies SCARATUNE_SANITIZE)" OFF)
if(SCARATUNE_BUILD_FUZZERS AND NOT SCARATUNE_SANITIZE)
  set(SCARATUNE_SANITIZE ON CACHE BOOL "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" FORCE)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Sanitize" AND NOT SCARATUNE_SANITIZE)
  message(FATAL_ERROR "CMAKE_BUILD_TYPE=Sanitize needs -DSCARATUNE_SANITIZE=ON")
endif()
if(SCARATUNE_SANITIZE)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCARATUNE_SANITIZE / SCARATUNE_BUILD_FUZZERS need clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # Every error aborts the test that met it (no recovery), so ctest sees it fail.
  set(SCARATUNE_SANITIZE_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${SCARATUNE_SANITIZE_FLAGS})
  if(SCARATUNE_BUILD_FUZZERS)
    # Coverage instrumentation of everything the fuzzer links (the library and
    # its own source, see spec_fuzzer below), not only the loader: nlohmann-json's
    # parser is inline header code, and the linker keeps one copy of it from
    # whichever object comes first, instrumented or not.
    set(SCARATUNE_FUZZ_COVERAGE -fsanitize=fuzzer-no-link)
    list(APPEND SCARATUNE_SANITIZE_FLAGS ${SCARATUNE_FUZZ_COVERAGE})
  endif()
  add_link_options(${SCARATUNE_SANITIZE_FLAGS})
  # -O1 with line tables: readable sanitizer stacks, half the build time of -O2 -g;
  # no NDEBUG, so Eigen's index and size assertions are on as well.
  # CMake creates this cache entry empty for a custom build type: fill it unless the user has.
  if(NOT CMAKE_CXX_FLAGS_SANITIZE)
    set(CMAKE_CXX_FLAGS_SANITIZE "-O1 -gline-tables-only" CACHE STRING "Flags of the Sanitize build type" FORCE)
  endif()
endif()

# Packages of the library's public link interface: found here and, through the
# installed scaratuneConfig.cmake, in every project that links scaratune::scaratune
# (arguments as for find_package, without REQUIRED).
set(SCARATUNE_CONFIG_DEPENDENCIES "")
macro(scaratune_dependency)
  find_package(${ARGV} REQUIRED)
  set(_scaratune_dependency ${ARGV})
  list(JOIN _scaratune_dependency " " _scaratune_dependency)
  string(APPEND SCARATUNE_CONFIG_DEPENDENCIES "find_dependency(${_scaratune_dependency})\n")
endmacro()
scaratune_dependency(Eigen3 3.4 NO_MODULE)
scaratune_dependency(Ceres 2.1)
scaratune_dependency(NLopt 2.7)
scaratune_dependency(nlohmann_json 3.11)
scaratune_dependency(OpenMP)
scaratune_dependency(Pagmo 2.18)
# URDF robots (model/urdf.h): urdfdom 3 reads the file; only src/model/urdf_chain.cc sees it.
scaratune_dependency(urdfdom)

include(GNUInstallDirs)

# The revision is read at every build (not once at configure time, which left
# results of later commits naming an old one), into a header that changes only
# with the commit.
set(SCARATUNE_REVISION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/scaratune_revision.h)
add_custom_target(scaratune_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${SCARATUNE_REVISION_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/revision.cmake
  BYPRODUCTS ${SCARATUNE_REVISION_HEADER}
  VERBATIM)

add_library(scaratune
  # core/
  src/core/files.cc
  src/core/host.cc
  src/core/json_reader.cc
  src/core/options_check.cc
  src/core/spec_error.cc
  src/core/version.cc
  # model/
  src/model/chain.cc
  src/model/chain_laws.cc
  src/model/model.cc
  src/model/planar_pair.cc
  src/model/regressor.cc
  src/model/sensor.cc
  src/model/urdf_chain.cc
  src/model/urdf_robot.cc
  # simulation/
  src/simulation/integrator.cc
  src/simulation/simulator.cc
  src/simulation/simulate_instances.cc
  # metrics/
  src/metrics/metrics.cc
  # study/
  src/study/distributions.cc
  src/study/pagmo_options.cc
  src/study/parameters.cc
  src/study/spec.cc
  src/study/spec_ceres.cc
  src/study/spec_optimizer.cc
  src/study/spec_log.cc
  src/study/spec_identification.cc
  src/study/identification_data.cc
  src/study/spec_robot.cc
  src/study/spec_sensor.cc
  src/study/spec_term.cc
  src/study/spec_uncertainty.cc
  src/study/study_rules.cc
  src/study/tuning_options.cc
  src/study/uncertainty_options.cc
  # uncertainty/
  src/uncertainty/statistics.cc
  src/uncertainty/uncertainty.cc
  # evaluation/
  src/evaluation/candidate.cc
  src/evaluation/cluster.cc
  src/evaluation/compare.cc
  src/evaluation/cost.cc
  src/evaluation/executor.cc
  src/evaluation/journal.cc
  src/evaluation/record_codec.cc
  src/evaluation/regress.cc
  src/evaluation/robustness.cc
  src/evaluation/runs.cc
  # identification/
  src/identification/base_parameters.cc
  src/identification/filter.cc
  src/identification/least_squares.cc
  src/identification/physical_consistency.cc
  src/identification/identify.cc
  # search/
  src/search/ceres_backend.cc
  src/search/gradient.cc
  src/search/nlopt_backend.cc
  src/search/pagmo_backend.cc
  src/search/pareto.cc
  src/search/gradient_policy.cc
  src/search/study_check.cc
  src/search/tuner.cc
  # outputs/
  src/outputs/output_lock.cc
  src/outputs/pareto_report.cc
  src/outputs/identification_log.cc
  src/outputs/identification_report.cc
  src/outputs/report.cc
  src/outputs/robustness_report.cc
  src/outputs/tuning_report.cc)
add_library(scaratune::scaratune ALIAS scaratune)
# 64 sources in 4 batches of 16 (version.cc is compiled alone, below).
set_target_properties(scaratune PROPERTIES UNITY_BUILD ${SCARATUNE_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 16)
target_include_directories(scaratune PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The modules' private headers (src/<module>/*.h), included as "<module>/name.h".
target_include_directories(scaratune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_features(scaratune PUBLIC cxx_std_17)
target_compile_definitions(scaratune PUBLIC JSON_DIAGNOSTICS=1)
# Only src/core/version.cc sees the version and revision, so a new commit recompiles
# one small file, not the library (and ccache keeps the rest); a file with its own
# definitions is left out of the unity batches, so that file is the small one.
set_source_files_properties(src/core/version.cc PROPERTIES COMPILE_DEFINITIONS "SCARATUNE_VERSION=\"${PROJECT_VERSION}\""
                            INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_dependencies(scaratune scaratune_revision)
# The closed loop's Simulate<T> instantiations (simulator.h declares them extern)
# alone, not in a unity batch, where GCC's inliner met its unit-growth limits and
# left the integrator's steps about 20 % slower (simulate_instances.cc).
set_source_files_properties(src/simulation/simulate_instances.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# -Wno-array-bounds: GCC 12 false positives inside nlohmann::json (GCC bug 106199 family).
target_compile_options(scaratune PRIVATE -Wall -Wextra "$<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds;-Wno-stringop-overflow>")
# Eigen's EIGEN_STRONG_INLINE is a plain `inline` on GCC and Clang, and GCC then
# leaves Eigen's small fixed-size copies out of line, among them the copy of every
# ceres::Jet's derivative vector: forcing them inline makes a Jet<double, 12>
# simulation about 2x faster and a double one about 15 % (results unchanged bit for
# bit). PUBLIC, so that every translation unit that sees Eigen agrees on it.
# Not in the sanitized build, which is for memory errors, not speed: there the
# forced inlining made src/simulation/simulator.cc take 1.6x as long to compile and
# tests/controllers_test.cc 3.2x at -O0.
if(NOT SCARATUNE_SANITIZE)
  target_compile_definitions(scaratune PUBLIC
    "$<$<CXX_COMPILER_ID:GNU,Clang>:EIGEN_STRONG_INLINE=__attribute__((always_inline)) inline>")
endif()
target_link_libraries(scaratune PUBLIC
  Eigen3::Eigen Ceres::ceres NLopt::nlopt nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX Pagmo::pagmo
  PRIVATE urdfdom::urdfdom_model)

# Studies across the ranks of an MPI job (cluster.h). Without Open MPI
# everything else builds, and mpirun is refused with a message.
option(SCARATUNE_WITH_MPI "Build the MPI executor when MPI is found" ON)
if(SCARATUNE_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  target_sources(scaratune PRIVATE src/evaluation/cluster_mpi.cc)
  target_link_libraries(scaratune PRIVATE MPI::MPI_CXX)
  # PRIVATE to the sources, yet a static library's consumers link it too.
  string(APPEND SCARATUNE_CONFIG_DEPENDENCIES "find_dependency(MPI COMPONENTS CXX)\n")
else()
  target_sources(scaratune PRIVATE src/evaluation/cluster_none.cc)
endif()

# Position-independent, so that shared objects (the Python module, a user's
# plugin) can link the static library; without semantic interposition GCC
# still inlines and calls the library's own functions directly.
set_target_properties(scaratune PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(scaratune PRIVATE "$<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>")

add_executable(scaratune_cli src/cli/main.cc)
set_target_properties(scaratune_cli PROPERTIES OUTPUT_NAME scaratune)
target_link_libraries(scaratune_cli PRIVATE scaratune::scaratune)
target_compile_options(scaratune_cli PRIVATE -Wall -Wextra)

# Install and export (docs/how-to/cpp.md): library, headers, CLI and
# the CMake package, so that find_package(scaratune 0.2) works from the prefix.
include(CMakePackageConfigHelpers)
set(SCARATUNE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/scaratune)
install(TARGETS scaratune EXPORT scaratuneTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS scaratune_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/scaratune DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT scaratuneTargets NAMESPACE scaratune:: DESTINATION ${SCARATUNE_CMAKE_DIR})
configure_package_config_file(cmake/scaratuneConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/scaratuneConfig.cmake
                              INSTALL_DESTINATION ${SCARATUNE_CMAKE_DIR})
# 0.x: a minor version may change the API, so 0.2 accepts 0.2.* only.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/scaratuneConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/scaratuneConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/scaratuneConfigVersion.cmake
        DESTINATION ${SCARATUNE_CMAKE_DIR})

option(SCARATUNE_BUILD_BENCH "Build the Google Benchmark programs" ON)
if(SCARATUNE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(scaratune_bench bench/simulate_bench.cc)
  target_link_libraries(scaratune_bench PRIVATE scaratune::scaratune benchmark::benchmark)
  # Per-candidate cost of the Evaluator besides the integration.
  add_executable(scaratune_evaluator_bench bench/evaluator_bench.cc)
  target_link_libraries(scaratune_evaluator_bench PRIVATE scaratune::scaratune benchmark::benchmark)
  target_compile_definitions(scaratune_evaluator_bench PRIVATE SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # A cost-plus-gradient evaluation against one cost evaluation (issue 16).
  add_executable(scaratune_gradient_bench bench/gradient_bench.cc)
  target_link_libraries(scaratune_gradient_bench PRIVATE scaratune::scaratune benchmark::benchmark)
  target_compile_definitions(scaratune_gradient_bench PRIVATE SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # The C++ baseline of bench/python_batch_bench.py (docs/how-to/cpp.md).
  add_executable(scaratune_batch_bench bench/evaluator_batch_bench.cc)
  target_link_libraries(scaratune_batch_bench PRIVATE scaratune::scaratune benchmark::benchmark)
  target_compile_definitions(scaratune_batch_bench PRIVATE SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # M and C q̇ + g of the six-axis arm against Orocos KDL's ChainDynParam (KDL: bench and tests only).
  find_package(orocos_kdl 1.5 REQUIRED)
  add_executable(scaratune_dynamics_bench bench/dynamics_bench.cc)
  target_include_directories(scaratune_dynamics_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(scaratune_dynamics_bench PRIVATE scaratune::scaratune ${orocos_kdl_LIBRARIES}
                        urdfdom::urdfdom_model benchmark::benchmark)
  target_compile_definitions(scaratune_dynamics_bench PRIVATE SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # Inverse-dynamics identification (regressor + QR + WLS) of the six-axis arm, issue 29.
  add_executable(scaratune_identification_bench bench/identification_bench.cc)
  target_link_libraries(scaratune_identification_bench PRIVATE scaratune::scaratune benchmark::benchmark)
  target_compile_definitions(scaratune_identification_bench PRIVATE SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  # SUNDIALS CVODE, benchmark-only: the reference the benchmark compares with.
  # Without it the benchmark builds without its CVODE cases.
  find_package(SUNDIALS 6 QUIET COMPONENTS cvode nvecserial sunlinsoldense sunmatrixdense)
  if(SUNDIALS_FOUND)
    target_link_libraries(scaratune_bench PRIVATE
      SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense)
    target_compile_definitions(scaratune_bench PRIVATE SCARATUNE_HAVE_CVODE=1)
  else()
    message(STATUS "SUNDIALS CVODE not found: scaratune_bench without the CVODE cases")
  endif()
endif()

if(SCARATUNE_BUILD_FUZZERS)
  # tests/fuzz/spec_fuzzer.cc; run it as scripts/test does (docs/development/testing.md).
  add_executable(spec_fuzzer tests/fuzz/spec_fuzzer.cc)
  target_compile_options(scaratune PRIVATE ${SCARATUNE_FUZZ_COVERAGE})
  target_compile_options(spec_fuzzer PRIVATE ${SCARATUNE_FUZZ_COVERAGE})
  target_link_libraries(spec_fuzzer PRIVATE scaratune::scaratune)
  target_link_options(spec_fuzzer PRIVATE -fsanitize=fuzzer)
endif()

if(SCARATUNE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  function(scaratune_test_program name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE scaratune::scaratune GTest::gtest_main)
    # The tests' own code is compiled for compile time (they test the library,
    # built with the build type's flags): spec_test.cc takes 0.64x its -O3 time
    # at -O1, and under the sanitizers 0.28x at -O0 without the fuzzer's coverage
    # of its -O1 time with it (docs/development/testing.md).
    if(SCARATUNE_SANITIZE)
      target_compile_options(${name} PRIVATE -O0)
    else()
      target_compile_options(${name} PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O1>)
    endif()
    target_compile_definitions(${name} PRIVATE
      SCARATUNE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
      SCARATUNE_CLI="$<TARGET_FILE:scaratune_cli>")
    # The tests run the CLI: its file is an input of the test program's link, not of its
    # compilation (add_dependencies would be), so that with Ninja the tests compile while the
    # library does (scripts/setup).
    set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:scaratune_cli>)
    # The linker keeps the first copy of an inline function or template that several
    # objects define, and the test objects come first on the link line: the library,
    # whole, goes before them, so that every test runs the library's optimised copies
    # of the simulator's templates, not the -O0/-O1 ones that some test instantiated
    # (with them, ParetoStudy.ThreeObjectivesTakeTheEpsilonGrid took 7x as long under
    # the sanitizers).
    target_link_options(${name} PRIVATE "LINKER:--whole-archive" "$<TARGET_FILE:scaratune>" "LINKER:--no-whole-archive")
    if(SCARATUNE_SANITIZE)
      # One ctest per suite, without the tests of tests/harden_skip.txt (cmake/suite_tests.cmake:
      # a sanitized process takes 0.3 s to start).
      if(name STREQUAL "scaratune_tests")
        set(prefix "")
      else()
        set(prefix "${name}.")
      endif()
      set(suites_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_suites.cmake)
      add_custom_command(OUTPUT ${suites_file}
        COMMAND ${CMAKE_COMMAND} -D TEST_EXECUTABLE=$<TARGET_FILE:${name}> -D TEST_PREFIX=${prefix}
                -D SKIP_FILE=${CMAKE_CURRENT_SOURCE_DIR}/tests/harden_skip.txt
                -D WORKING_DIRECTORY=${CMAKE_CURRENT_BINARY_DIR} -D ENVIRONMENT=SCARATUNE_FIGURES=off
                -D OUTPUT=${suites_file}
                -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/suite_tests.cmake
        DEPENDS ${name} ${CMAKE_CURRENT_SOURCE_DIR}/tests/harden_skip.txt
                ${CMAKE_CURRENT_SOURCE_DIR}/cmake/suite_tests.cmake
        COMMENT "Listing the suites of ${name}" VERBATIM)
      add_custom_target(${name}_suites ALL DEPENDS ${suites_file})
      file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake
           "if(EXISTS \"${suites_file}\")\n  include(\"${suites_file}\")\nelse()\n"
           "  add_test(${name}_NOT_BUILT ${name}_NOT_BUILT)\nendif()\n")
      set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${name}_include.cmake)
    else()
      gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT SCARATUNE_FIGURES=off)
    endif()
  endfunction()
  file(GLOB SCARATUNE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cc)
  # The allocation tests replace the global operator new, so each is a program of its own.
  foreach(allocation_test allocation_test rigid_body_dynamics_allocation_test chain_laws_allocation_test)
    list(REMOVE_ITEM SCARATUNE_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tests/${allocation_test}.cc)
    scaratune_test_program(${allocation_test} tests/${allocation_test}.cc)
  endforeach()
  # Every other <unit>_test.cc in one test program: one link instead of one per
  # unit and, with SCARATUNE_UNITY_BUILD, batches of 5 sources. Each file keeps
  # its helpers in a namespace named after it, so batches do not collide. Batches of 5,
  # not 7: on 2 cores the last batch then waits less for the longest (a fresh Release
  # build with Ninja, at 2c0995f: 263 s with 5, 281 s with 7).
  scaratune_test_program(scaratune_tests ${SCARATUNE_TEST_SOURCES})
  set_target_properties(scaratune_tests PROPERTIES UNITY_BUILD ${SCARATUNE_UNITY_BUILD} UNITY_BUILD_BATCH_SIZE 5)
  # Orocos KDL, the independent oracle of the rigid-body dynamics (tests/rigid_body_dynamics_test.cc):
  # in the tests only, never in the library. Its config sets no imported target.
  find_package(orocos_kdl 1.5 REQUIRED)
  target_include_directories(scaratune_tests PRIVATE ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(scaratune_tests PRIVATE ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
  # tests/consumer/: a separate project built against an install of this build
  # (not in sanitized builds: the consumer is not built with the sanitizers).
  if(NOT SCARATUNE_SANITIZE)
    add_test(NAME install.consumer_project
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_test
                     -DCOMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/consumer/run_consumer_test.cmake)
  endif()
  # The project's own cost regression files (data/regression/README.md).
  file(GLOB SCARATUNE_REGRESSION_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/regression/*.json)
  foreach(regression_file ${SCARATUNE_REGRESSION_FILES})
    get_filename_component(regression_name ${regression_file} NAME_WE)
    add_test(NAME regress.${regression_name} COMMAND scaratune_cli regress ${regression_file})
  endforeach()
  # scripts/study on every study file, with a small evaluation budget, so a
  # shipped study that scripts/study cannot run fails CI.
  file(GLOB_RECURSE SCARATUNE_STUDY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/studies/*.json)
  foreach(study_file ${SCARATUNE_STUDY_FILES})
    file(RELATIVE_PATH study_rel ${CMAKE_CURRENT_SOURCE_DIR}/studies ${study_file})
    string(REGEX REPLACE "\\.json$" "" study_id ${study_rel})
    string(REPLACE "/" "." study_id ${study_id})
    add_test(NAME study_script.${study_id}
             COMMAND ${CMAKE_COMMAND} -E env SCARATUNE_SKIP_SETUP=1 SCARATUNE_BIN=$<TARGET_FILE:scaratune_cli>
                     SCARATUNE_RESULTS=${CMAKE_CURRENT_BINARY_DIR}/study_script/${study_id} SCARATUNE_MAX_EVALUATIONS=5
                     bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/study ${study_file})
  endforeach()
  # The module floors (docs/development/layout.md): no upward include, and the check
  # itself fails on planted faults.
  add_test(NAME layout.check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layout)
  add_test(NAME layout.check_rejects_planted_faults
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/check_layout_test.py)
  # No routine in include/ or src/ over 80 lines without a "Long:" reason above it
  # (scripts/long_functions), and the script finds planted ones.
  add_test(NAME long_functions.check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/long_functions --check)
  add_test(NAME long_functions.finds_planted_functions
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/long_functions_test.py)
  # The stochastic goldens (data/regression/stochastic/) against their independent
  # computation (tests/stochastic_goldens.py; the C++ side is in the unit tests).
  add_test(NAME stochastic_goldens.check
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/stochastic_goldens.py --check
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/regression/stochastic/streams.json)
  # --- docs: the manual's checks (docs/development/docs.md) -----------------------------
  # The generated blocks of docs/ are up to date with their sources (data/regression, bench/results,
  # schema/, python/scaratune_module.cc), and the CLI reference with `scaratune --help`.
  add_test(NAME docs.generated COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs --check
           paper-results tuned-results optimizer-quality optimizer-decision gradient-payoff simulate-bench
           python-batch mpi-scaling robustness-studies pareto-studies throughput scipy-example studies
           study-format output-files python-api)
  add_test(NAME docs.cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/docs --check cli
           --cli $<TARGET_FILE:scaratune_cli>)
  # README and docs/ hold together: links, reachability, no commit hashes, no paths outside the repository.
  add_test(NAME docs.pages COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/docs/check_docs.py)
  if(NOT SCARATUNE_SANITIZE)
    # schema/study.schema.json and the reader agree; the output files match their schemas.
    add_test(NAME docs.study_schema COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/docs/check_study_schema.py
             $<TARGET_FILE:scaratune_cli>)
    add_test(NAME docs.output_schemas COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/docs/check_output_schemas.py
             $<TARGET_FILE:scaratune_cli>)
  endif()
  # --- end of docs ---------------------------------------------------------------------
  # The suite draws no figure (about 0.1 s of gnuplot each, hundreds of them): the tests of
  # the figures turn them on for themselves (tests/test_util.h, ScopedEnvironment).
  set(SCARATUNE_TEST_ENVIRONMENT SCARATUNE_FIGURES=off)
  get_property(scaratune_tests_here DIRECTORY PROPERTY TESTS)
  set_property(TEST ${scaratune_tests_here} APPEND PROPERTY ENVIRONMENT ${SCARATUNE_TEST_ENVIRONMENT})
endif()

# python/: the module `scaratune` (pybind11), if found; not in sanitized builds.
option(SCARATUNE_BUILD_PYTHON "Build the Python module (needs pybind11-dev and python3-dev)" ON)
if(SCARATUNE_BUILD_PYTHON AND NOT SCARATUNE_SANITIZE)
  add_subdirectory(python)
endif()

