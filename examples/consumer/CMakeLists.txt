# A downstream project built against an installed hlmpc (see README, "Use from CMake").
cmake_minimum_required(VERSION 3.22)
project(hlmpc_consumer LANGUAGES CXX)
find_package(hlmpc CONFIG REQUIRED)
add_executable(hlmpc-consumer main.cpp)
target_link_libraries(hlmpc-consumer PRIVATE hlmpc::hlmpc)
