find_package(doctest REQUIRED)
include(doctest)

set(HLMPC_TEST_SOURCES
  models/models.test.cpp
)

add_executable(hlmpc_tests test_main.cpp ${HLMPC_TEST_SOURCES})
target_link_libraries(hlmpc_tests PRIVATE hlmpc::hlmpc doctest::doctest hlmpc_warnings)
doctest_discover_tests(hlmpc_tests)
