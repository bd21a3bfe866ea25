find_package(doctest REQUIRED)
include(doctest)

set(HLMPC_TEST_SOURCES
  models/models.test.cpp
  mpc/mpc.test.cpp
  solvers/solvers.test.cpp
)

add_executable(hlmpc_tests test_main.cpp ${HLMPC_TEST_SOURCES})
target_link_libraries(hlmpc_tests PRIVATE hlmpc::hlmpc doctest::doctest hlmpc_warnings)
target_include_directories(hlmpc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
doctest_discover_tests(hlmpc_tests)
