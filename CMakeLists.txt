cmake_minimum_required(VERSION 3.22)
project(hlmpc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only learning-based high-level model predictive control")

set(HLMPC_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(HLMPC_TOP_LEVEL ON)
endif()

option(HLMPC_BUILD_TESTS "Build the hlmpc tests" ${HLMPC_TOP_LEVEL})
option(HLMPC_BUILD_EXAMPLES "Build the hlmpc example programs" ${HLMPC_TOP_LEVEL})
option(HLMPC_BUILD_BENCHMARKS "Build the hlmpc benchmarks" ${HLMPC_TOP_LEVEL})
option(HLMPC_BUILD_PYTHON "Build the Python module where pybind11 is found" ${HLMPC_TOP_LEVEL})
option(HLMPC_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(HLMPC_WITH_IPOPT "Build the IPOPT solver back end where IPOPT is found" ON)
option(HLMPC_WITH_SUMO "Build the SUMO co-simulation where SUMO is found" ON)
# The programs library and the unit tests each as one translation unit (docs/architecture.md):
# a clean build costs much less; an edit recompiles the whole unit.
option(HLMPC_UNITY_BUILD "Compile the programs library and the unit tests as one translation unit each" ON)

if(HLMPC_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt 2.7 REQUIRED)
find_package(Threads REQUIRED)

add_library(hlmpc INTERFACE)
add_library(hlmpc::hlmpc ALIAS hlmpc)
target_compile_features(hlmpc INTERFACE cxx_std_20)
target_include_directories(hlmpc INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hlmpc INTERFACE Eigen3::Eigen NLopt::nlopt Threads::Threads)

# IPOPT is an optional, separately linked back end (header hlmpc/solvers/ipopt_solver.hpp).
include(cmake/FindIpoptTarget.cmake)
# SUMO likewise: the co-simulation (headers hlmpc/sumo/) links libsumocpp.
include(cmake/FindSumoTarget.cmake)

# Warnings for the project's own targets only; never forced on users of hlmpc.
add_library(hlmpc_warnings INTERFACE)
target_compile_options(hlmpc_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror)

if(HLMPC_TOP_LEVEL)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()

# The programs library (src/programs): for the programs, the Python module, the benchmarks and
# the tests only; never installed.
if(HLMPC_BUILD_EXAMPLES OR HLMPC_BUILD_PYTHON OR HLMPC_BUILD_TESTS OR HLMPC_BUILD_BENCHMARKS)
  add_subdirectory(src/programs)
endif()
# The tests before the examples, whose targets they name only in their commands: make starts the
# targets of a clean build in this order as they become ready, and the tests' single unit is
# the longest job (docs/architecture.md).
if(HLMPC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(HLMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HLMPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(HLMPC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(HLMPC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

find_package(Doxygen QUIET)
if(DOXYGEN_FOUND AND HLMPC_TOP_LEVEL)
  set(DOXYGEN_PROJECT_NAME hlmpc)
  set(DOXYGEN_EXTRACT_ALL NO)
  set(DOXYGEN_WARN_IF_UNDOCUMENTED YES)
  set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
  set(DOXYGEN_EXCLUDE_SYMBOLS "detail" "hlmpc::detail::*")
  set(DOXYGEN_ENABLE_PREPROCESSING YES)
  set(DOXYGEN_GENERATE_LATEX NO)
  set(DOXYGEN_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/docs)
  set(DOXYGEN_USE_MDFILE_AS_MAINPAGE ${PROJECT_SOURCE_DIR}/README.md)
  doxygen_add_docs(docs ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/README.md
                   COMMENT "API reference (Doxygen)")
endif()

# Installation: headers, the exported target and a package config.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/hlmpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS hlmpc EXPORT hlmpcTargets)
install(EXPORT hlmpcTargets NAMESPACE hlmpc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hlmpc)
configure_package_config_file(cmake/hlmpcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/hlmpcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hlmpc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/hlmpcConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/hlmpcConfig.cmake ${PROJECT_BINARY_DIR}/hlmpcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hlmpc)
