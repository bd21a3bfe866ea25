add_executable(hlmpc-models-demo models_demo.cpp)
target_link_libraries(hlmpc-models-demo PRIVATE hlmpc::hlmpc hlmpc_warnings)

find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(hlmpc-solve solve.cpp)
target_link_libraries(hlmpc-solve PRIVATE hlmpc::hlmpc CLI11::CLI11 nlohmann_json::nlohmann_json
                                          hlmpc_warnings)
if(HLMPC_HAVE_IPOPT)
  target_link_libraries(hlmpc-solve PRIVATE hlmpc_ipopt)
endif()
add_executable(hlmpc-closed-loop closed_loop.cpp)
target_link_libraries(hlmpc-closed-loop PRIVATE hlmpc::hlmpc hlmpc_warnings)
add_executable(hlmpc-custom-model custom_model.cpp)
target_link_libraries(hlmpc-custom-model PRIVATE hlmpc::hlmpc hlmpc_warnings)
# The closed-loop programs: command line (CLI11) and JSON output.
foreach(program eval episode train stress search)
  add_executable(hlmpc-${program} ${program}.cpp)
  target_link_libraries(hlmpc-${program} PRIVATE hlmpc::hlmpc CLI11::CLI11
                                                 nlohmann_json::nlohmann_json hlmpc_warnings)
  if(HLMPC_HAVE_SUMO)
    target_link_libraries(hlmpc-${program} PRIVATE hlmpc_sumo)
  endif()
endforeach()
