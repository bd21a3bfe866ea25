find_package(doctest REQUIRED)
include(doctest)

set(HLMPC_TEST_SOURCES
  core/name_table.test.cpp
  models/models.test.cpp
  plant/plant.test.cpp
  mpc/mpc.test.cpp
  solvers/solvers.test.cpp
  solvers/active_set.test.cpp
  solvers/rate_bounds.test.cpp
  scenario/scenario.test.cpp
  scenario/centreline.test.cpp
  scenario/reactive_flow.test.cpp
  closed_loop/closed_loop.test.cpp
  closed_loop/faults.test.cpp
  learning/learning.test.cpp
  learning/redecision.test.cpp
)

# The tests that start threads. In sanitizer builds they are a program of their own,
# hlmpc_parallel_tests (below), which ThreadSanitizer runs; CI's AddressSanitizer run leaves
# them out (scripts/run-sanitizers.sh), so that its build of hlmpc_tests leaves them out too.
set(HLMPC_THREAD_TEST_SOURCES parallel/threads.test.cpp)
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  list(APPEND HLMPC_TEST_SOURCES ${HLMPC_THREAD_TEST_SOURCES})
endif()

# The unit tests' sources are an object library, first in this directory, so that a clean build
# starts them as early as it can: with OPTIMIZE_DEPENDENCIES they do not wait for the libraries
# they link (make otherwise builds a target only after those), and they are the longest job.
add_library(hlmpc_tests_unit OBJECT ${HLMPC_TEST_SOURCES})
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(hlmpc_tests_unit PUBLIC hlmpc_solvers doctest::doctest nlohmann_json::nlohmann_json
                                       PRIVATE hlmpc_warnings)
target_include_directories(hlmpc_tests_unit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(hlmpc_tests_unit PROPERTIES OPTIMIZE_DEPENDENCIES ON)
# One translation unit: the test files instantiate the same templates (the solvers' Eigen
# expressions for each model's sizes, the closed loop, the trainer, the evaluation), and the
# first instantiation is what costs. All eleven files together compile in 123 s of CPU, against
# 162 s in two batches of six and 235 s as eleven files (measured on this 2-core machine). While
# writing tests, configure with -DHLMPC_UNITY_BUILD=OFF to recompile only the edited file; the
# files then share a precompiled header instead.
if(HLMPC_UNITY_BUILD)
  set_target_properties(hlmpc_tests_unit PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
else()
  target_precompile_headers(hlmpc_tests_unit PRIVATE <doctest/doctest.h> <nlohmann/json.hpp>
                            "${PROJECT_SOURCE_DIR}/include/hlmpc/hlmpc.hpp"
                            "${PROJECT_SOURCE_DIR}/src/programs/solvers.hpp")
endif()
# doctest's main(), compiled once for every test program.
add_library(hlmpc_test_main OBJECT test_main.cpp)
target_link_libraries(hlmpc_test_main PRIVATE doctest::doctest)

add_executable(hlmpc_tests $<TARGET_OBJECTS:hlmpc_test_main>)
target_link_libraries(hlmpc_tests PRIVATE hlmpc_tests_unit)
doctest_discover_tests(hlmpc_tests)

# The example programs, run as tests.
if(HLMPC_BUILD_EXAMPLES)
  add_test(NAME example_custom_model COMMAND hlmpc-custom-model)
  add_test(NAME example_closed_loop COMMAND hlmpc-closed-loop)
  add_test(NAME solve_json_instance COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/instance.json)
  set_tests_properties(solve_json_instance PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
  add_test(NAME solve_json_active_set COMMAND hlmpc-solve --solver active-set ${CMAKE_CURRENT_SOURCE_DIR}/data/instance.json)
  set_tests_properties(solve_json_active_set PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
  add_test(NAME solve_json_rate_limited COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/instance_rate_limited.json)
  set_tests_properties(solve_json_rate_limited PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
  add_test(NAME solve_json_unreachable_u_prev COMMAND sh -c "echo '{\"x0\":[30,-2.5,0,5,0,0],\"x_goal\":[50,2.5,0,2,0,0],\"z\":[45,-1,0.1,6,0,0,1,1,1,1,1,1,2],\"u_prev\":[0,0.9],\"mpc\":\"rate-limited\"}' | $<TARGET_FILE:hlmpc-solve> - 2>&1")
  set_tests_properties(solve_json_unreachable_u_prev PROPERTIES PASS_REGULAR_EXPRESSION "u_prev\\[1\\] = 0.9")
  add_test(NAME solve_json_bad_rate_bound COMMAND sh -c "echo '{\"x0\":[30,-2.5,0,5,0,0],\"x_goal\":[50,2.5,0,2,0,0],\"z\":[45,-1,0.1,6,0,0,1,1,1,1,1,1,2],\"input_rate_lower\":[null,0.5]}' | $<TARGET_FILE:hlmpc-solve> - 2>&1")
  set_tests_properties(solve_json_bad_rate_bound PROPERTIES PASS_REGULAR_EXPRESSION "input_rate_lower\\[1\\]")
  add_test(NAME eval_rate_limited COMMAND hlmpc-eval --method mpc-he --trials 4 --threads 2 --seed 3 --mpc rate-limited
                                         --json ${CMAKE_CURRENT_BINARY_DIR}/eval_rate_limited.json)
  set_tests_properties(eval_rate_limited PROPERTIES PASS_REGULAR_EXPRESSION "mpc rate-limited;.*m/s.3, 0 bound-to-bound steering reversals")
  add_test(NAME eval_bad_mpc COMMAND hlmpc-eval --method mpc-he --trials 2 --mpc car)
  set_tests_properties(eval_bad_mpc PROPERTIES WILL_FAIL TRUE)
  add_test(NAME solve_json_bad_value COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_instance.json)
  set_tests_properties(solve_json_bad_value PROPERTIES WILL_FAIL TRUE)
  add_test(NAME solve_json_bad_value_message COMMAND hlmpc-solve ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_instance.json)
  set_tests_properties(solve_json_bad_value_message PROPERTIES PASS_REGULAR_EXPRESSION "instance 1: z\\[11\\] = \"x\"")

  add_test(NAME stress_short COMMAND hlmpc-stress --instances 200 --episodes 6 --threads 2)
  set_tests_properties(stress_short PROPERTIES PASS_REGULAR_EXPRESSION "\"step_violations\": 0")
  add_test(NAME eval_short COMMAND hlmpc-eval --method mpc-he --trials 4 --threads 2 --seed 3
                                   --json ${CMAKE_CURRENT_BINARY_DIR}/eval_short.json)
  set_tests_properties(eval_short PROPERTIES PASS_REGULAR_EXPRESSION "MPC-HE +4 ")
  add_test(NAME eval_active_set COMMAND hlmpc-eval --method mpc-he --trials 4 --threads 2 --seed 3
                                       --solver active-set --json ${CMAKE_CURRENT_BINARY_DIR}/eval_as.json)
  set_tests_properties(eval_active_set PROPERTIES PASS_REGULAR_EXPRESSION "MPC-HE +4 ")
  add_test(NAME eval_bad_solver COMMAND hlmpc-eval --method mpc-he --trials 2 --solver simplex)
  set_tests_properties(eval_bad_solver PROPERTIES WILL_FAIL TRUE)
  add_test(NAME eval_reference_scenario COMMAND hlmpc-eval --method mpc-he --trials 2 --scenario reference --curriculum 1)
  set_tests_properties(eval_reference_scenario PROPERTIES PASS_REGULAR_EXPRESSION "scenario reference, curriculum 1")
  add_test(NAME eval_bad_trials COMMAND hlmpc-eval --method mpc-he --trials 0)
  set_tests_properties(eval_bad_trials PROPERTIES WILL_FAIL TRUE)
  add_test(NAME eval_bad_method COMMAND hlmpc-eval --method mpc-xx)
  set_tests_properties(eval_bad_method PROPERTIES WILL_FAIL TRUE)
  foreach(bad 0 -0.5 nan often)
    string(MAKE_C_IDENTIFIER "${bad}" name)
    add_test(NAME eval_bad_decision_period_${name} COMMAND hlmpc-eval --method mpc-he --trials 2 --decision-period ${bad})
    set_tests_properties(eval_bad_decision_period_${name} PROPERTIES PASS_REGULAR_EXPRESSION "--decision-period")
    add_test(NAME eval_bad_decision_period_${name}_fails COMMAND hlmpc-eval --method mpc-he --trials 2 --decision-period ${bad})
    set_tests_properties(eval_bad_decision_period_${name}_fails PROPERTIES WILL_FAIL TRUE)
  endforeach()
  add_test(NAME eval_decision_period_json COMMAND hlmpc-eval --method mpc-he --trials 2 --threads 2 --decision-period 1.5
                                         --json ${CMAKE_CURRENT_BINARY_DIR}/eval_period.json)
  set_tests_properties(eval_decision_period_json PROPERTIES PASS_REGULAR_EXPRESSION "MPC-HE +2 ")

  # One episode, plotted by the repository's script where Python has matplotlib.
  find_program(HLMPC_PLOT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT HLMPC_PLOT_PYTHON)
    find_program(HLMPC_PLOT_PYTHON NAMES python3)
  endif()
  set(episode_dir ${CMAKE_CURRENT_BINARY_DIR}/episode_test)
  add_test(NAME episode_csv COMMAND hlmpc-episode --method mpc-he --seed 1 --trial 4 --out ${episode_dir})
  set_tests_properties(episode_csv PROPERTIES FIXTURES_SETUP episode PASS_REGULAR_EXPRESSION "MPC-HE, success")
  if(HLMPC_PLOT_PYTHON)
    execute_process(COMMAND ${HLMPC_PLOT_PYTHON} -c "import matplotlib"
                    RESULT_VARIABLE matplotlib_missing OUTPUT_QUIET ERROR_QUIET)
  endif()
  include(${CMAKE_CURRENT_SOURCE_DIR}/program_files_tests.cmake)
  # Training: a short run of each method, its policy evaluated, a killed run resumed.
  set(train_dir ${CMAKE_CURRENT_BINARY_DIR}/train_test)
  add_test(NAME train_crl_short COMMAND hlmpc-train --method mpc-crl --updates 2,1,1 --seed 3 --out ${train_dir}/crl)
  set_tests_properties(train_crl_short PROPERTIES FIXTURES_SETUP trained_crl PASS_REGULAR_EXPRESSION "MPC-CRL: 4 updates")
  add_test(NAME train_se3_short COMMAND hlmpc-train --method mpc-se3-crl --updates 1,1,1 --out ${train_dir}/se3)
  set_tests_properties(train_se3_short PROPERTIES FIXTURES_SETUP trained_se3 PASS_REGULAR_EXPRESSION "MPC-SE3-CRL: 3 updates")
  add_test(NAME eval_trained_crl COMMAND hlmpc-eval --method mpc-crl --policy ${train_dir}/crl/policy.json --trials 2)
  set_tests_properties(eval_trained_crl PROPERTIES FIXTURES_REQUIRED trained_crl PASS_REGULAR_EXPRESSION "MPC-CRL +2 ")
  add_test(NAME eval_trained_se3 COMMAND hlmpc-eval --method mpc-se3-crl --policy ${train_dir}/se3/policy.json --trials 2)
  set_tests_properties(eval_trained_se3 PROPERTIES FIXTURES_REQUIRED trained_se3 PASS_REGULAR_EXPRESSION "MPC-SE3-CRL +2 ")
  add_test(NAME eval_wrong_layout COMMAND hlmpc-eval --method mpc-se3-crl --policy ${train_dir}/crl/policy.json --trials 2)
  set_tests_properties(eval_wrong_layout PROPERTIES FIXTURES_REQUIRED trained_crl PASS_REGULAR_EXPRESSION "has the augmented layout, but MPC-SE3-CRL needs se3")
  add_test(NAME eval_wrong_layout_fails COMMAND hlmpc-eval --method mpc-se3-crl --policy ${train_dir}/crl/policy.json --trials 2)
  set_tests_properties(eval_wrong_layout_fails PROPERTIES FIXTURES_REQUIRED trained_crl WILL_FAIL TRUE)
  add_test(NAME episode_trained_crl COMMAND hlmpc-episode --method mpc-crl --policy ${train_dir}/crl/policy.json --out ${train_dir}/episode)
  set_tests_properties(episode_trained_crl PROPERTIES FIXTURES_REQUIRED trained_crl PASS_REGULAR_EXPRESSION "MPC-CRL, ")
  add_test(NAME train_bad_updates COMMAND hlmpc-train --method mpc-crl --updates 1,2 --out ${train_dir}/bad)
  set_tests_properties(train_bad_updates PROPERTIES WILL_FAIL TRUE)
  add_test(NAME eval_road_needs_sumo COMMAND hlmpc-eval --method mpc-he --trials 2 --road ring)
  set_tests_properties(eval_road_needs_sumo PROPERTIES WILL_FAIL TRUE)
  if(HLMPC_HAVE_SUMO)
    # The SUMO co-simulation through the programs: evaluation, one episode, fine-tuning.
    add_test(NAME eval_sumo_short COMMAND hlmpc-eval --method mpc-he --trials 3 --sim sumo --threads 2
                                      --json ${CMAKE_CURRENT_BINARY_DIR}/eval_sumo.json)
    set_tests_properties(eval_sumo_short PROPERTIES PASS_REGULAR_EXPRESSION "MPC-HE +3 .*in SUMO \\(straight road\\)")
    add_test(NAME eval_sumo_ring COMMAND hlmpc-eval --method mpc-he --trials 2 --sim sumo --road ring)
    set_tests_properties(eval_sumo_ring PROPERTIES PASS_REGULAR_EXPRESSION "in SUMO \\(ring road\\)")
    add_test(NAME eval_sumo_reference_refused COMMAND hlmpc-eval --method mpc-he --trials 2 --sim sumo --scenario reference)
    set_tests_properties(eval_sumo_reference_refused PROPERTIES WILL_FAIL TRUE)
    add_test(NAME episode_sumo COMMAND hlmpc-episode --method mpc-he --sim sumo --road ring --trial 2 --out ${train_dir}/episode_sumo)
    set_tests_properties(episode_sumo PROPERTIES FIXTURES_SETUP episode_sumo PASS_REGULAR_EXPRESSION "MPC-HE, ")
    if(HLMPC_PLOT_PYTHON AND NOT matplotlib_missing)
      add_test(NAME episode_sumo_plot COMMAND ${HLMPC_PLOT_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/plot_episode.py ${train_dir}/episode_sumo)
      set_tests_properties(episode_sumo_plot PROPERTIES FIXTURES_REQUIRED episode_sumo PASS_REGULAR_EXPRESSION "world.png")
    endif()
    add_test(NAME eval_sumo_trained_crl COMMAND hlmpc-eval --method mpc-crl --policy ${train_dir}/crl/policy.json --trials 2 --sim sumo)
    set_tests_properties(eval_sumo_trained_crl PROPERTIES FIXTURES_REQUIRED trained_crl PASS_REGULAR_EXPRESSION "MPC-CRL +2 ")
    add_test(NAME train_sumo_fine_tune COMMAND hlmpc-train --method mpc-crl --sim sumo --resume ${train_dir}/crl --out ${train_dir}/crl_sumo --updates 1)
    set_tests_properties(train_sumo_fine_tune PROPERTIES FIXTURES_REQUIRED trained_crl PASS_REGULAR_EXPRESSION "MPC-CRL: 1 updates")
    add_test(NAME train_sumo_resume_after_sigkill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh
             $<TARGET_FILE:hlmpc-train> ${train_dir}/sumo_resume 1 rerun
             --method mpc-crl --sim sumo --resume ${train_dir}/crl --updates 2 --checkpoint-every 1)
    set_tests_properties(train_sumo_resume_after_sigkill PROPERTIES FIXTURES_REQUIRED trained_crl
                         PASS_REGULAR_EXPRESSION "byte-identical" RUN_SERIAL TRUE)
    add_test(NAME train_sumo_needs_source COMMAND hlmpc-train --method mpc-crl --sim sumo --out ${train_dir}/no_source)
    set_tests_properties(train_sumo_needs_source PROPERTIES WILL_FAIL TRUE)
  endif()
  add_test(NAME train_resume_after_sigkill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh
           $<TARGET_FILE:hlmpc-train> ${train_dir}/resume 2 resume
           --method mpc-crl --seed 7 --updates 1,2,1 --checkpoint-every 2 --threads 2)
  set_tests_properties(train_resume_after_sigkill PROPERTIES PASS_REGULAR_EXPRESSION "byte-identical" RUN_SERIAL TRUE)

  # The default learner's short once-per-episode run (the moving goal), which the next test
  # compares with.
  add_test(NAME train_once_short_budget COMMAND hlmpc-train --method mpc-crl --seed 31 --threads 2
           --updates 2,6,12 --scenarios-per-update 4 --out ${train_dir}/once_short_budget)
  set_tests_properties(train_once_short_budget PROPERTIES FIXTURES_SETUP once_short_budget
                       PASS_REGULAR_EXPRESSION "MPC-CRL: 20 updates" RUN_SERIAL TRUE)
  # The default learner learns: those 20 updates beat the untrained policy (same seed, same
  # network initialisation) by 20 points (measured: 94 % against 60 % on these 100 held-out
  # scenarios, 94.0 % against 53.5 % on the first 200; 100 updates gave 98.0 %).
  add_test(NAME train_improves_success COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/learning_improves_test.sh
           $<TARGET_FILE:hlmpc-train> $<TARGET_FILE:hlmpc-eval> ${train_dir}/improves 0.2 100
           "--method mpc-crl --seed 31 --threads 2 --updates 0,0,0"
           "@${train_dir}/once_short_budget")
  set_tests_properties(train_improves_success PROPERTIES FIXTURES_REQUIRED once_short_budget
                       PASS_REGULAR_EXPRESSION "raised the success rate" RUN_SERIAL TRUE)
  # With the paper's static goal, re-deciding every second beats deciding once with the same short
  # budget of 30 updates, by 10 points asserted (measured on these 100 held-out scenarios, once
  # against re-deciding: 39 % against 83 % with training seed 32; on the first 200: 36.5 % against
  # 84.0 % with seed 32, 60.5 % against 83.5 % with seed 31, 56.0 % against 78.5 % with seed 33;
  # with 50 updates seed 32 gave 68.5 % against 86.0 %, seed 31 80.0 % against 82.0 %). With the
  # moving goal it does not (docs/experiments/results-log.md for three full seeds).
  add_test(NAME train_once_short_budget_static_goal COMMAND hlmpc-train --method mpc-crl --seed 32 --threads 2
           --updates 3,9,18 --scenarios-per-update 4 --goal static --out ${train_dir}/once_short_budget_static)
  set_tests_properties(train_once_short_budget_static_goal PROPERTIES FIXTURES_SETUP once_short_budget_static
                       PASS_REGULAR_EXPRESSION "MPC-CRL: 30 updates" RUN_SERIAL TRUE)
  add_test(NAME train_redeciding_beats_once COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/learning_improves_test.sh
           $<TARGET_FILE:hlmpc-train> $<TARGET_FILE:hlmpc-eval> ${train_dir}/redeciding 0.1 100
           "@${train_dir}/once_short_budget_static"
           "--method mpc-crl --seed 32 --threads 2 --updates 3,9,18 --scenarios-per-update 4 --goal static --decision-period 1")
  set_tests_properties(train_redeciding_beats_once PROPERTIES FIXTURES_REQUIRED once_short_budget_static
                       PASS_REGULAR_EXPRESSION "raised the success rate" RUN_SERIAL TRUE)
  # A killed re-deciding run resumes byte-identically too.
  add_test(NAME train_resume_redeciding_after_sigkill COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/resume_test.sh
           $<TARGET_FILE:hlmpc-train> ${train_dir}/resume_redeciding 2 resume
           --method mpc-crl --seed 7 --updates 1,2,1 --checkpoint-every 2 --threads 2 --decision-period 1)
  set_tests_properties(train_resume_redeciding_after_sigkill PROPERTIES PASS_REGULAR_EXPRESSION "byte-identical" RUN_SERIAL TRUE)
  # The paper's preset, and bad values of the learner's options.
  add_test(NAME train_paper_preset COMMAND hlmpc-train --method mpc-crl --preset paper --updates 1,1,1 --out ${train_dir}/paper)
  set_tests_properties(train_paper_preset PROPERTIES PASS_REGULAR_EXPRESSION "MPC-CRL: 3 updates")
  foreach(bad "--preset;fast" "--estimator;newton" "--perturb;weights" "--directions;0"
              "--perturbation-std;-1" "--rank-shaping;maybe" "--output-map;polar"
              "--learning-rate;0" "--decay-every;0" "--solver;simplex" "--scenarios-per-update;0"
              "--decision-period;0" "--decision-period;-1" "--redecision-estimator;newton"
              "--parameter-std;0" "--speed-reference;ego")
    list(GET bad 0 flag)
    string(REPLACE "--" "" name ${flag})
    list(GET bad 1 value)
    string(MAKE_C_IDENTIFIER "${name}_${value}" name)
    add_test(NAME train_bad_${name} COMMAND hlmpc-train --method mpc-crl --updates 1,1,1 ${bad} --out ${train_dir}/bad_${name})
    list(GET bad 1 value)
    set_tests_properties(train_bad_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${flag}.*${value}|${value}.*${flag}|${flag}")
    add_test(NAME train_bad_${name}_fails COMMAND hlmpc-train --method mpc-crl --updates 1,1,1 ${bad} --out ${train_dir}/bad_${name})
    set_tests_properties(train_bad_${name}_fails PROPERTIES WILL_FAIL TRUE)
  endforeach()
  add_test(NAME train_central_antithetic COMMAND hlmpc-train --method mpc-crl --updates 1,1,1 --central --out ${train_dir}/bad_central)
  set_tests_properties(train_central_antithetic PROPERTIES PASS_REGULAR_EXPRESSION "--central applies to --estimator coordinate")
  # A run trained with the default (moving) goal records it, its policy is evaluated with it by
  # default, and its checkpoint is not continued with the static goal.
  add_test(NAME train_goal_recorded_and_checked
           COMMAND bash -c "rm -rf ${train_dir}/goal && $<TARGET_FILE:hlmpc-train> --method mpc-crl --updates 1,1,1 --threads 2 --out ${train_dir}/goal && $<TARGET_FILE:hlmpc-eval> --method mpc-crl --policy ${train_dir}/goal/policy.json --trials 2 --threads 2 && $<TARGET_FILE:hlmpc-train> --method mpc-crl --updates 1,1,1 --goal static --threads 2 --out ${train_dir}/goal --resume ${train_dir}/goal")
  set_tests_properties(train_goal_recorded_and_checked PROPERTIES PASS_REGULAR_EXPRESSION "mpc paper, moving goal.*the checkpoint's goal is moving, this run's is static")
  add_test(NAME train_speed_reference_once COMMAND hlmpc-train --method mpc-crl --updates 1,1,1 --speed-reference gap --out ${train_dir}/bad_speed_once)
  set_tests_properties(train_speed_reference_once PROPERTIES PASS_REGULAR_EXPRESSION "--speed-reference gap applies to re-deciding policies")
  # The per-scenario decision search: the summary's keys, and bad values.
  add_test(NAME search_short COMMAND hlmpc-search --trials 3 --seed 5 --budget 16 --population 8 --threads 2
                                    --json ${CMAKE_CURRENT_BINARY_DIR}/search_short.json)
  set_tests_properties(search_short PROPERTIES PASS_REGULAR_EXPRESSION "of 3 scenarios .*budget 16")
  foreach(bad "--budget;0" "--population;1" "--trials;0" "--curriculum;4" "--solver;simplex")
    list(GET bad 0 flag)
    string(REPLACE "--" "" name ${flag})
    add_test(NAME search_bad_${name} COMMAND hlmpc-search ${bad})
    set_tests_properties(search_bad_${name} PROPERTIES WILL_FAIL TRUE)
  endforeach()

  if(HLMPC_PLOT_PYTHON AND NOT matplotlib_missing)
    add_test(NAME training_plot COMMAND ${HLMPC_PLOT_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/plot_training.py
             --out ${train_dir}/fig2.png ${train_dir}/crl ${train_dir}/se3)
    set_tests_properties(training_plot PROPERTIES FIXTURES_REQUIRED "trained_crl;trained_se3" PASS_REGULAR_EXPRESSION "fig2.png")
    add_test(NAME episode_plot COMMAND ${HLMPC_PLOT_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/plot_episode.py ${episode_dir})
    set_tests_properties(episode_plot PROPERTIES FIXTURES_REQUIRED episode PASS_REGULAR_EXPRESSION "keyframes.png")
  else()
    message(STATUS "python3 with matplotlib not found: the episode plotting test is skipped")
  endif()
  if(HLMPC_PLOT_PYTHON)
    # Where the collisions are: MPC-HE with the static goal collides in most trials, all behind
    # a flow car (docs/experiments/results-log.md), so two of six are replayed.
    set(geometry_dir ${CMAKE_CURRENT_BINARY_DIR}/collision_geometry)
    add_test(NAME collision_geometry
             COMMAND bash -c "rm -rf ${geometry_dir} && $<TARGET_FILE:hlmpc-eval> --method mpc-he --goal static --trials 6 --seed 3 --threads 2 --csv ${geometry_dir} && ${HLMPC_PLOT_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/collision_geometry.py --trials-csv ${geometry_dir}/trials.csv --seed 3 --method mpc-he --goal static --bin $<TARGET_FILE_DIR:hlmpc-episode> --out ${geometry_dir}/collisions.csv --limit 2")
    set_tests_properties(collision_geometry PROPERTIES PASS_REGULAR_EXPRESSION "2 of 2: a flow car .*wrote .*collisions.csv")
  endif()
endif()

# MPI: 2 ranks against 1 process (evaluation, training), and a rank killed mid-run.
if(HLMPC_HAVE_MPI AND HLMPC_BUILD_EXAMPLES)
  foreach(what eval train resume)
    add_test(NAME mpi_${what} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh ${what}
             ${HLMPC_MPIEXEC} ${PROJECT_BINARY_DIR}/bin ${CMAKE_CURRENT_BINARY_DIR}/mpi_${what})
    set_tests_properties(mpi_${what} PROPERTIES PASS_REGULAR_EXPRESSION "same|byte-identical"
                         RUN_SERIAL TRUE TIMEOUT 300)
  endforeach()
  if(HLMPC_HAVE_SUMO)
    add_test(NAME mpi_eval_sumo COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh eval-sumo
             ${HLMPC_MPIEXEC} ${PROJECT_BINARY_DIR}/bin ${CMAKE_CURRENT_BINARY_DIR}/mpi_eval_sumo)
    set_tests_properties(mpi_eval_sumo PROPERTIES PASS_REGULAR_EXPRESSION "same" RUN_SERIAL TRUE
                         TIMEOUT 300)
  endif()
endif()

# The Python module: pytest against the programs, and the PyTorch training example.
if(HLMPC_HAVE_PYTHON_MODULE AND HLMPC_BUILD_EXAMPLES)
  set(python_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HLMPC_BIN=${PROJECT_BINARY_DIR}/bin")
  execute_process(COMMAND ${HLMPC_PYTHON_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(NOT pytest_missing)
    add_test(NAME python_module COMMAND ${HLMPC_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                                        ${PROJECT_SOURCE_DIR}/python/tests)
    set_tests_properties(python_module PROPERTIES ENVIRONMENT "${python_env}")
  else()
    message(STATUS "pytest or numpy missing for ${HLMPC_PYTHON_EXECUTABLE}: the Python module's tests are skipped")
  endif()
  execute_process(COMMAND ${HLMPC_PYTHON_EXECUTABLE} -c "import torch"
                  RESULT_VARIABLE torch_missing OUTPUT_QUIET ERROR_QUIET)
  if(NOT torch_missing)
    set(torch_dir ${CMAKE_CURRENT_BINARY_DIR}/train_torch_test)
    add_test(NAME python_train_torch
             COMMAND bash -c "rm -rf ${torch_dir} && ${HLMPC_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/train_torch.py --out ${torch_dir}/policy.json --updates 1,1,1 --scenarios 2 --directions 1 && $<TARGET_FILE:hlmpc-eval> --method mpc-crl --policy ${torch_dir}/policy.json --trials 2")
    set_tests_properties(python_train_torch PROPERTIES ENVIRONMENT "${python_env}"
                         PASS_REGULAR_EXPRESSION "MPC-CRL +2 ")
    # The PPO baseline on DecisionEnv, a few seconds of it; its policy file runs in hlmpc-eval.
    set(ppo_dir ${CMAKE_CURRENT_BINARY_DIR}/ppo_test)
    add_test(NAME python_ppo_decisions
             COMMAND bash -c "rm -rf ${ppo_dir} && mkdir -p ${ppo_dir} && ${HLMPC_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/ppo_decisions.py --out ${ppo_dir}/policy.json --minutes 0.05 --envs 2 --threads 2 && $<TARGET_FILE:hlmpc-eval> --method mpc-crl --policy ${ppo_dir}/policy.json --trials 2")
    set_tests_properties(python_ppo_decisions PROPERTIES ENVIRONMENT "${python_env}"
                         PASS_REGULAR_EXPRESSION "MPC-CRL +2 ")
  else()
    message(STATUS "python3-torch missing: the PyTorch training example's test is skipped")
  endif()
endif()

# The optional IPOPT back end.
if(HLMPC_HAVE_IPOPT)
  add_executable(hlmpc_ipopt_tests $<TARGET_OBJECTS:hlmpc_test_main> solvers/ipopt.test.cpp)
  target_link_libraries(hlmpc_ipopt_tests PRIVATE hlmpc_ipopt hlmpc_solvers doctest::doctest hlmpc_warnings)
  target_include_directories(hlmpc_ipopt_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  doctest_discover_tests(hlmpc_ipopt_tests TEST_PREFIX "ipopt: ")
endif()
if(HLMPC_HAVE_IPOPT AND HLMPC_BUILD_EXAMPLES)
  add_test(NAME solve_json_ipopt COMMAND hlmpc-solve --solver ipopt ${CMAKE_CURRENT_SOURCE_DIR}/data/instance.json)
  set_tests_properties(solve_json_ipopt PROPERTIES PASS_REGULAR_EXPRESSION "\"status\":\"converged\"")
endif()

if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_executable(hlmpc_parallel_tests $<TARGET_OBJECTS:hlmpc_test_main> ${HLMPC_THREAD_TEST_SOURCES})
  target_link_libraries(hlmpc_parallel_tests PRIVATE hlmpc_solvers doctest::doctest
                                                     nlohmann_json::nlohmann_json hlmpc_warnings)
  target_include_directories(hlmpc_parallel_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  doctest_discover_tests(hlmpc_parallel_tests)
endif()

# Counts heap allocations with a replaced operator new, so it is a program of its own. Not in
# sanitizer builds: the sanitizers replace operator new themselves.
if(NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  add_executable(hlmpc_allocation_tests $<TARGET_OBJECTS:hlmpc_test_main> solvers/no_allocation.test.cpp)
  target_link_libraries(hlmpc_allocation_tests PRIVATE hlmpc_solvers doctest::doctest hlmpc_warnings)
  target_include_directories(hlmpc_allocation_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # GCC 12 pairs the replaced operator new with the free() inside the replaced delete when it
  # inlines both, and warns of a mismatch that is not one.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(hlmpc_allocation_tests PRIVATE -Wno-mismatched-new-delete)
  endif()
  doctest_discover_tests(hlmpc_allocation_tests TEST_PREFIX "allocation: ")
endif()

# The SUMO co-simulation, where SUMO is installed (.ci/run installs it).
if(HLMPC_HAVE_SUMO)
  add_executable(hlmpc_sumo_tests $<TARGET_OBJECTS:hlmpc_test_main> sumo/sumo.test.cpp)
  target_link_libraries(hlmpc_sumo_tests PRIVATE hlmpc_sumo hlmpc_solvers doctest::doctest hlmpc_warnings)
  doctest_discover_tests(hlmpc_sumo_tests)
endif()

# What the sanitizer builds run (scripts/run-sanitizers.sh): the unit tests, and SUMO's where it
# is installed, as one target, so that make builds them side by side (two targets named on its
# command line are built one after the other).
add_custom_target(hlmpc_sanitizer_tests)
add_dependencies(hlmpc_sanitizer_tests hlmpc_tests)
if(HLMPC_HAVE_SUMO)
  add_dependencies(hlmpc_sanitizer_tests hlmpc_sumo_tests)
endif()

# A fresh build directory has no timings of earlier runs, so CTest would start the longest tests
# in the order they are declared, several of them last, and leave a core idle at the end (563 s
# against 521 s for the whole suite with -j2, measured on the same 2-core machine). Their
# durations [s] measured there, as COST, make CTest start them first.
foreach(entry
    "train_redeciding_beats_once;75" "train_once_short_budget_static_goal;35"
    "shipped_policy_mpc-se3-crl;68" "mpi_resume;21" "train_resume_redeciding_after_sigkill;32"
    "shipped_policy_mpc-rl;29" "train_sumo_resume_after_sigkill;26" "shipped_policy_mpc-crl;24"
    "train_once_short_budget;23" "python_module;23" "train_improves_success;22" "mpi_train;16"
    "train_resume_after_sigkill;18" "train_se3_short;16" "train_crl_short;14"
    "train_goal_recorded_and_checked;11" "python_ppo_decisions;9" "train_plot_option;8")
  list(GET entry 0 name)
  list(GET entry 1 seconds)
  if(TEST ${name})  # (the tests of SUMO, MPI and Python exist where those are installed)
    set_tests_properties(${name} PROPERTIES COST ${seconds})
  endif()
endforeach()
