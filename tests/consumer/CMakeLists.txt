# A project outside scaratune's build that uses it as an installed package
# (built by tests/consumer/run_consumer_test.cmake against a temporary prefix).
cmake_minimum_required(VERSION 3.25)
project(scaratune_consumer LANGUAGES CXX)

set(SCARATUNE_VERSION_REQUIRED 0.2 CACHE STRING "Version passed to find_package(scaratune)")
find_package(scaratune ${SCARATUNE_VERSION_REQUIRED} REQUIRED)

add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE scaratune::scaratune)
