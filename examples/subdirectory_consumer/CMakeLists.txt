# A downstream project that vendors hlmpc with add_subdirectory (see README, "Use from CMake").
cmake_minimum_required(VERSION 3.22)
project(hlmpc_subdirectory_consumer LANGUAGES CXX)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. hlmpc)
add_executable(hlmpc-subdirectory-consumer ${CMAKE_CURRENT_SOURCE_DIR}/../consumer/main.cpp)
target_link_libraries(hlmpc-subdirectory-consumer PRIVATE hlmpc::hlmpc)
