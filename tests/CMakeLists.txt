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

# The example programs, run as tests.
if(HLMPC_BUILD_EXAMPLES)
  add_test(NAME example_custom_model COMMAND hlmpc-custom-model)
  add_test(NAME example_closed_loop COMMAND hlmpc-closed-loop)
  add_test(NAME solve_json_instance COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/instance.json)
  set_tests_properties(solve_json_instance PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
  add_test(NAME solve_json_bad_value COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_instance.json)
  set_tests_properties(solve_json_bad_value PROPERTIES WILL_FAIL TRUE)
  add_test(NAME solve_json_bad_value_message COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_instance.json)
  set_tests_properties(solve_json_bad_value_message PROPERTIES PASS_REGULAR_EXPRESSION "instance 1: z\\[11\\] = \"x\"")
endif()

# The optional IPOPT back end.
if(HLMPC_HAVE_IPOPT)
  add_executable(hlmpc_ipopt_tests test_main.cpp solvers/ipopt.test.cpp)
  target_link_libraries(hlmpc_ipopt_tests PRIVATE hlmpc_ipopt doctest::doctest hlmpc_warnings)
  target_include_directories(hlmpc_ipopt_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  doctest_discover_tests(hlmpc_ipopt_tests TEST_PREFIX "ipopt: ")
endif()
if(HLMPC_HAVE_IPOPT AND HLMPC_BUILD_EXAMPLES)
  add_test(NAME solve_json_ipopt COMMAND hlmpc-solve --solver ipopt ${CMAKE_CURRENT_SOURCE_DIR}/data/instance.json)
  set_tests_properties(solve_json_ipopt PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
endif()

# Counts heap allocations with a replaced operator new, so it is a program of its own.
add_executable(hlmpc_allocation_tests test_main.cpp solvers/no_allocation.test.cpp)
target_link_libraries(hlmpc_allocation_tests PRIVATE hlmpc::hlmpc doctest::doctest hlmpc_warnings)
target_include_directories(hlmpc_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
doctest_discover_tests(hlmpc_allocation_tests TEST_PREFIX "allocation: ")
