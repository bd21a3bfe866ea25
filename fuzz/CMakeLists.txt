# libFuzzer targets (clang only): cmake --preset fuzz, or scripts/run-fuzzers.sh.
find_package(nlohmann_json 3 REQUIRED)
foreach(target json_instance policy_file)
  add_executable(hlmpc-fuzz-${target} ${target}.fuzz.cpp)
  target_link_libraries(hlmpc-fuzz-${target} PRIVATE hlmpc::hlmpc nlohmann_json::nlohmann_json)
  target_compile_options(hlmpc-fuzz-${target} PRIVATE -fsanitize=fuzzer,address,undefined
                                                      -fno-sanitize-recover=all)
  target_link_options(hlmpc-fuzz-${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
