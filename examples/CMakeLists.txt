add_executable(hlmpc-models-demo models_demo.cpp)
target_link_libraries(hlmpc-models-demo PRIVATE hlmpc::hlmpc hlmpc_warnings)
