# The programs library: what the hlmpc programs, the Python module, the benchmarks and the tests
# share, compiled once. Users of hlmpc never need it: hlmpc::hlmpc stays header-only.
find_package(nlohmann_json 3 REQUIRED)

# hlmpc_programs: the one instantiation of each real-time solver for the programs' car
# (solvers.cpp) and the programs' file handling (files.cpp).
add_library(hlmpc_programs STATIC files.cpp solvers.cpp)
target_include_directories(hlmpc_programs PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hlmpc_programs PUBLIC hlmpc::hlmpc PRIVATE hlmpc_warnings)

# hlmpc_programs_solve: hlmpc-solve's solver choice (solve.cpp), the only file of the programs
# that sees NLopt's and IPOPT's solvers. Apart, because IPOPT's MUMPS brings a sequential MPI
# stub library (libmpiseq) that must not meet the MPI of hlmpc-eval and hlmpc-train.
add_library(hlmpc_programs_solve STATIC solve.cpp)
target_link_libraries(hlmpc_programs_solve PUBLIC hlmpc_programs nlohmann_json::nlohmann_json
                                           PRIVATE hlmpc_warnings)
if(HLMPC_HAVE_IPOPT)
  target_link_libraries(hlmpc_programs_solve PRIVATE hlmpc_ipopt)
endif()

# Both are linked into the Python module, a shared object.
set_target_properties(hlmpc_programs hlmpc_programs_solve PROPERTIES
                      POSITION_INDEPENDENT_CODE ON)
