# The programs library: what the hlmpc programs, the Python module, the benchmarks and the tests
# share, compiled once. Users of hlmpc never need it: hlmpc::hlmpc stays header-only.
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)

# hlmpc_solvers: the one instantiation of each real-time solver for the programs' car
# (solvers.cpp), for the programs, the Python module, the tests and the benchmarks.
add_library(hlmpc_solvers STATIC solvers.cpp)
target_include_directories(hlmpc_solvers PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hlmpc_solvers PUBLIC hlmpc::hlmpc PRIVATE hlmpc_warnings)

# hlmpc_programs, for the programs and the Python module: the evaluation of hlmpc-eval and
# hlmpc.evaluate, one translation unit per (scenario, solver) pair
# (evaluation_<scenario>_<solver>.cpp, dispatched by evaluation.cpp); the closed-loop worlds of
# hlmpc.LaneChangeEnv and hlmpc.DecisionEnv (environments.cpp); the common command-line
# flags and the programs' command lines, the one file that compiles CLI11 (command_line.cpp); the
# files around the work (files.cpp); the policy files, the one file that parses and writes them
# (policies.cpp).
set(evaluation_pairs evaluation_paper_active_set.cpp evaluation_paper_structured.cpp
                     evaluation_reference_active_set.cpp evaluation_reference_structured.cpp)
if(HLMPC_HAVE_SUMO)
  list(APPEND evaluation_pairs evaluation_sumo_active_set.cpp evaluation_sumo_structured.cpp)
endif()
add_library(hlmpc_programs STATIC evaluation.cpp ${evaluation_pairs} environments.cpp
                           command_line.cpp files.cpp policies.cpp)
target_link_libraries(hlmpc_programs PUBLIC hlmpc_solvers nlohmann_json::nlohmann_json
                                     PRIVATE CLI11::CLI11 hlmpc_warnings)
# One translation unit (HLMPC_UNITY_BUILD): its files instantiate the same closed loop for the
# same car, and only the first instantiation costs much. The files compile in about 30 s of
# CPU together, against 94 s one by one with a shared precompiled header (measured on this
# 2-core machine); the pair files stay apart in the source, and in a build with
# -DHLMPC_UNITY_BUILD=OFF, where they compile in parallel and share a precompiled header.
if(HLMPC_UNITY_BUILD)
  set_target_properties(hlmpc_programs PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
else()
  target_precompile_headers(hlmpc_programs PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/options.hpp"
                            "${PROJECT_SOURCE_DIR}/include/hlmpc/closed_loop/evaluation.hpp")
endif()
# The SUMO pairs: SUMO's headers and HLMPC_HAVE_SUMO for the library's own files only (the
# Python module links libsumocpp through them but compiles no SUMO code).
if(HLMPC_HAVE_SUMO)
  target_link_libraries(hlmpc_programs PRIVATE hlmpc_sumo)
endif()

# hlmpc_programs_solve: hlmpc-solve's solver choice (solve.cpp), the only file of the programs
# that sees NLopt's and IPOPT's solvers, and its entry point (solve_main.cpp). Apart, because
# IPOPT's MUMPS brings a sequential MPI stub library (libmpiseq) that must not meet the MPI of
# hlmpc-eval and hlmpc-train. One translation unit (HLMPC_UNITY_BUILD): both instantiate the
# JSON instance's reading and writing.
add_library(hlmpc_programs_solve STATIC solve.cpp solve_main.cpp)
target_link_libraries(hlmpc_programs_solve PUBLIC hlmpc_programs PRIVATE hlmpc_warnings)
if(HLMPC_UNITY_BUILD)
  set_target_properties(hlmpc_programs_solve PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()
if(HLMPC_HAVE_IPOPT)
  target_link_libraries(hlmpc_programs_solve PRIVATE hlmpc_ipopt)
endif()

# All three are linked into the Python module, a shared object.
set_target_properties(hlmpc_solvers hlmpc_programs hlmpc_programs_solve PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)

# hlmpc_program_mains, for the programs of examples/ only: their entry points
# (<program>_main.cpp, declared in mains.hpp), one translation unit (HLMPC_UNITY_BUILD). The six
# programs instantiate the same closed loop, trainer and search: together they compile in about
# 35 s of CPU, against 115 s as six programs (measured on this 2-core machine).
if(HLMPC_BUILD_EXAMPLES)
  add_library(hlmpc_program_mains STATIC eval_main.cpp episode_main.cpp train_main.cpp
                                         stress_main.cpp search_main.cpp policy_main.cpp)
  target_link_libraries(hlmpc_program_mains PUBLIC hlmpc_programs PRIVATE hlmpc_warnings)
  if(HLMPC_HAVE_SUMO)
    target_link_libraries(hlmpc_program_mains PUBLIC hlmpc_sumo)
  endif()
  if(HLMPC_UNITY_BUILD)
    set_target_properties(hlmpc_program_mains PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()

  # MPI (optional, Debian's libopenmpi-dev): hlmpc-eval and hlmpc-train spread their episodes over
  # the ranks of mpirun or srun (hlmpc/distributed/, docs/distributed.md).
  option(HLMPC_WITH_MPI "Build hlmpc-eval and hlmpc-train with MPI where it is found" ON)
  set(HLMPC_HAVE_MPI OFF)
  if(HLMPC_WITH_MPI)
    find_package(MPI COMPONENTS CXX QUIET)
    if(MPI_CXX_FOUND)
      set(HLMPC_HAVE_MPI ON)
      target_link_libraries(hlmpc_program_mains PUBLIC MPI::MPI_CXX)
      target_compile_definitions(hlmpc_program_mains PRIVATE HLMPC_HAVE_MPI=1)
    endif()
  endif()
  message(STATUS "hlmpc: MPI for hlmpc-eval and hlmpc-train ${HLMPC_HAVE_MPI}")
  set(HLMPC_HAVE_MPI ${HLMPC_HAVE_MPI} PARENT_SCOPE)
  if(HLMPC_HAVE_MPI)
    set(HLMPC_MPIEXEC ${MPIEXEC_EXECUTABLE} PARENT_SCOPE)
  endif()
endif()
