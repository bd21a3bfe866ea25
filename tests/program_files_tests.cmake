# The files around the programs' work (included by tests/CMakeLists.txt, with the examples): the
# shipped policies and their stated success rates, output paths checked before the work, input
# paths that say what is wrong with them, --plot, and --help with its defaults and an example.
set(files_dir ${CMAKE_CURRENT_BINARY_DIR}/files_test)
file(MAKE_DIRECTORY ${files_dir})
file(WRITE ${files_dir}/empty.json "")

# Each shipped policy, through the default path (no --policy), against policies/README.md.
foreach(entry "MPC-CRL;mpc-crl" "MPC-RL;mpc-rl" "MPC-SE3-CRL;mpc-se3-crl")
  list(GET entry 0 method)
  list(GET entry 1 name)
  add_test(NAME shipped_policy_${name}
           COMMAND ${CMAKE_COMMAND} -DEVAL=$<TARGET_FILE:hlmpc-eval> -DMETHOD=${method}
                   -DNAME=${name} -DTABLE=${PROJECT_SOURCE_DIR}/policies/README.md
                   -DOUT=${files_dir}/shipped -P ${CMAKE_CURRENT_SOURCE_DIR}/shipped_policy_test.cmake)
endforeach()
add_test(NAME episode_shipped_policy
         COMMAND hlmpc-episode --method mpc-crl --seed 2026 --trial 0 --out ${files_dir}/episode)
set_tests_properties(episode_shipped_policy PROPERTIES PASS_REGULAR_EXPRESSION
                     "using the shipped policy .*policies/mpc-crl.json")
add_test(NAME eval_no_shipped_policy COMMAND hlmpc-eval --method mpc-crl --trials 2)
set_tests_properties(eval_no_shipped_policy PROPERTIES ENVIRONMENT HLMPC_DATA_DIR=${files_dir}/none
                     PASS_REGULAR_EXPRESSION "needs --policy FILE: no shipped policy at")
add_test(NAME policy_export_info
         COMMAND bash -c "$<TARGET_FILE:hlmpc-policy> export ${PROJECT_SOURCE_DIR}/policies/mpc-rl.json ${files_dir}/exported/rl.json && $<TARGET_FILE:hlmpc-policy> info ${files_dir}/exported/rl.json")
set_tests_properties(policy_export_info PROPERTIES PASS_REGULAR_EXPRESSION
                     "layout augmented, network 10-128-128-128-128-13.*optimiser state: none")

# Output paths: checked before the first trial (the 10^6 trials would take an hour), parents
# created.
add_test(NAME eval_json_is_directory COMMAND hlmpc-eval --method mpc-he --trials 1000000 --json ${files_dir})
set_tests_properties(eval_json_is_directory PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION
                     "--json .*files_test is a directory")
add_test(NAME eval_csv_is_file COMMAND hlmpc-eval --method mpc-he --trials 1000000 --csv ${files_dir}/empty.json)
set_tests_properties(eval_csv_is_file PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION "is a file, not a directory")
add_test(NAME eval_json_parent_created
         COMMAND bash -c "rm -rf ${files_dir}/new && $<TARGET_FILE:hlmpc-eval> --method mpc-he --trials 2 --json ${files_dir}/new/sub/eval.json && test -s ${files_dir}/new/sub/eval.json")
add_test(NAME train_out_is_file COMMAND hlmpc-train --method mpc-crl --updates 1000,1000,1000 --out ${files_dir}/empty.json)
set_tests_properties(train_out_is_file PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION "--out .* is a file, not a directory")
add_test(NAME search_json_is_directory COMMAND hlmpc-search --trials 100000 --json ${files_dir})
set_tests_properties(search_json_is_directory PROPERTIES TIMEOUT 30 PASS_REGULAR_EXPRESSION "is a directory")
add_test(NAME episode_out_is_file COMMAND hlmpc-episode --method mpc-he --out ${files_dir}/empty.json)
set_tests_properties(episode_out_is_file PROPERTIES PASS_REGULAR_EXPRESSION "is a file, not a directory")

# Input paths.
add_test(NAME eval_policy_is_directory COMMAND hlmpc-eval --method mpc-crl --policy ${files_dir} --trials 2)
set_tests_properties(eval_policy_is_directory PROPERTIES PASS_REGULAR_EXPRESSION "--policy .*files_test is a directory")
add_test(NAME eval_policy_empty COMMAND hlmpc-eval --method mpc-crl --policy ${files_dir}/empty.json --trials 2)
set_tests_properties(eval_policy_empty PROPERTIES PASS_REGULAR_EXPRESSION "--policy .*empty.json is empty")
add_test(NAME eval_policy_missing COMMAND hlmpc-eval --method mpc-crl --policy ${files_dir}/no.json --trials 2)
set_tests_properties(eval_policy_missing PROPERTIES PASS_REGULAR_EXPRESSION "--policy .*no.json does not exist")
add_test(NAME solve_input_is_directory COMMAND hlmpc-solve ${files_dir})
set_tests_properties(solve_input_is_directory PROPERTIES PASS_REGULAR_EXPRESSION "input .*files_test is a directory")
add_test(NAME train_resume_missing COMMAND hlmpc-train --method mpc-crl --resume ${files_dir}/none)
set_tests_properties(train_resume_missing PROPERTIES PASS_REGULAR_EXPRESSION "--resume .*checkpoint.json does not exist")

# --help: every program names its defaults and ends with an example command.
foreach(program solve eval episode train stress search policy closed-loop custom-model models-demo)
  add_test(NAME help_${program} COMMAND hlmpc-${program} --help)
  set_tests_properties(help_${program} PROPERTIES PASS_REGULAR_EXPRESSION "\nExample: hlmpc-${program}[^\n]*\n+$")
endforeach()
foreach(program eval episode train search stress)
  add_test(NAME help_defaults_${program} COMMAND hlmpc-${program} --help)
  set_tests_properties(help_defaults_${program} PROPERTIES PASS_REGULAR_EXPRESSION "--max-iterations INT:INT in \\[1 - 100000\\]=200")
endforeach()

# The programs draw their own plots, where a Python with matplotlib is installed.
if(HLMPC_PLOT_PYTHON AND NOT matplotlib_missing)
  add_test(NAME eval_plot
           COMMAND bash -c "rm -rf ${files_dir}/eval_plot && $<TARGET_FILE:hlmpc-eval> --method mpc-he --trials 4 --plot ${files_dir}/eval_plot && test -s ${files_dir}/eval_plot/outcomes.png && test -s ${files_dir}/eval_plot/solve_times.png")
  add_test(NAME episode_plot_option
           COMMAND bash -c "rm -rf ${files_dir}/episode_plot && $<TARGET_FILE:hlmpc-episode> --method mpc-he --trial 4 --out ${files_dir}/episode_plot --plot && test -s ${files_dir}/episode_plot/keyframes.png && test -s ${files_dir}/episode_plot/profiles.png")
  add_test(NAME train_plot_option
           COMMAND bash -c "rm -rf ${files_dir}/train_plot && $<TARGET_FILE:hlmpc-train> --method mpc-crl --updates 1,1,1 --scenarios-per-update 1 --out ${files_dir}/train_plot --plot && test -s ${files_dir}/train_plot/rewards.png")
endif()
