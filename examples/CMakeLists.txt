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
# The closed-loop programs: each a main function around its entry point in the programs library
# (hlmpc_program_mains, src/programs/<program>_main.cpp), compiled there once, together.
foreach(program eval episode train stress search policy)
  add_executable(hlmpc-${program} ${program}.cpp)
  target_link_libraries(hlmpc-${program} PRIVATE hlmpc_program_mains hlmpc_warnings)
endforeach()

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
