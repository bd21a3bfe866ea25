add_executable(hlmpc-models-demo models_demo.cpp)
target_link_libraries(hlmpc-models-demo PRIVATE hlmpc::hlmpc hlmpc_warnings)

find_package(nlohmann_json 3 REQUIRED)
# The programs below share the programs library (src/programs): the solvers, compiled once.
add_executable(hlmpc-solve solve.cpp)
target_link_libraries(hlmpc-solve PRIVATE hlmpc_programs_solve hlmpc_warnings)
add_executable(hlmpc-closed-loop closed_loop.cpp)
target_link_libraries(hlmpc-closed-loop PRIVATE hlmpc_solvers hlmpc_warnings)
add_executable(hlmpc-custom-model custom_model.cpp)
target_link_libraries(hlmpc-custom-model PRIVATE hlmpc::hlmpc hlmpc_warnings)
# The closed-loop programs: command line (programs::CommandLine) and JSON output.
foreach(program eval episode train stress search policy)
  add_executable(hlmpc-${program} ${program}.cpp)
  target_link_libraries(hlmpc-${program} PRIVATE hlmpc_programs nlohmann_json::nlohmann_json
                                                 hlmpc_warnings)
  if(HLMPC_HAVE_SUMO)
    target_link_libraries(hlmpc-${program} PRIVATE hlmpc_sumo)
  endif()
endforeach()

# MPI (optional, Debian's libopenmpi-dev): hlmpc-eval and hlmpc-train spread their episodes over
# the ranks of mpirun or srun (hlmpc/distributed/, docs/distributed.md).
option(HLMPC_WITH_MPI "Build hlmpc-eval and hlmpc-train with MPI where it is found" ON)
set(HLMPC_HAVE_MPI OFF)
if(HLMPC_WITH_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(HLMPC_HAVE_MPI ON)
    foreach(program eval train)
      target_link_libraries(hlmpc-${program} PRIVATE MPI::MPI_CXX)
      target_compile_definitions(hlmpc-${program} PRIVATE HLMPC_HAVE_MPI=1)
    endforeach()
  endif()
endif()
message(STATUS "hlmpc: MPI for hlmpc-eval and hlmpc-train ${HLMPC_HAVE_MPI}")
set(HLMPC_HAVE_MPI ${HLMPC_HAVE_MPI} PARENT_SCOPE)
if(HLMPC_HAVE_MPI)
  set(HLMPC_MPIEXEC ${MPIEXEC_EXECUTABLE} PARENT_SCOPE)
endif()

# The data the programs find beside their bin/ directory (src/programs/files.hpp): the
# shipped policies and the plotting scripts, copied into the build tree and installed alike.
file(GLOB hlmpc_shipped_policies CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/policies/*.json)
file(GLOB hlmpc_plot_scripts CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot_*.py)
foreach(file ${hlmpc_shipped_policies})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${PROJECT_BINARY_DIR}/share/hlmpc/policies/${name} COPYONLY)
endforeach()
foreach(file ${hlmpc_plot_scripts})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${PROJECT_BINARY_DIR}/share/hlmpc/scripts/${name} COPYONLY)
endforeach()
install(TARGETS hlmpc-solve hlmpc-eval hlmpc-episode hlmpc-train hlmpc-stress hlmpc-search
                hlmpc-policy RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES ${hlmpc_shipped_policies} DESTINATION ${CMAKE_INSTALL_DATADIR}/hlmpc/policies)
install(FILES ${hlmpc_plot_scripts} DESTINATION ${CMAKE_INSTALL_DATADIR}/hlmpc/scripts)
