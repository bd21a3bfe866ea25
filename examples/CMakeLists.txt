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
add_executable(hlmpc-eval eval.cpp)
target_link_libraries(hlmpc-eval PRIVATE hlmpc::hlmpc CLI11::CLI11 nlohmann_json::nlohmann_json
                                         hlmpc_warnings)
add_executable(hlmpc-episode episode.cpp)
target_link_libraries(hlmpc-episode PRIVATE hlmpc::hlmpc CLI11::CLI11
                                            nlohmann_json::nlohmann_json hlmpc_warnings)
add_executable(hlmpc-train train.cpp)
target_link_libraries(hlmpc-train PRIVATE hlmpc::hlmpc CLI11::CLI11 nlohmann_json::nlohmann_json
                                          hlmpc_warnings)
add_executable(hlmpc-stress stress.cpp)
target_link_libraries(hlmpc-stress PRIVATE hlmpc::hlmpc CLI11::CLI11
                                           nlohmann_json::nlohmann_json hlmpc_warnings)
