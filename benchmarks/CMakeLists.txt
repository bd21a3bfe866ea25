find_package(benchmark REQUIRED)
add_executable(hlmpc-bench-models models.bench.cpp)
target_link_libraries(hlmpc-bench-models PRIVATE hlmpc::hlmpc benchmark::benchmark hlmpc_warnings)
