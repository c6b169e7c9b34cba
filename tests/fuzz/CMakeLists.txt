# The fuzz targets of the readers (README, "Fuzzing and sanitizers"). One source per reader
# defines LLVMFuzzerTestOneInput. With RINGJUMP_FUZZ (clang) each becomes a libFuzzer program
# fuzz_<name>; in every other build each becomes fuzz_replay_<name>, a plain program that runs
# the target over its seed corpus and some thousands of generated inputs, a CTest test.
set(fuzz_targets shape_json optimize_problem study_json shape_csv calibration_csv checkpoint
                 shard_csv constants_json)
set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})

if(NOT RINGJUMP_FUZZ)
  add_library(fuzz_replay_main OBJECT replay_main.cpp)  # compiled once for them all
  target_link_libraries(fuzz_replay_main PRIVATE ringjump_warnings)
endif()

foreach(target ${fuzz_targets})
  if(RINGJUMP_FUZZ)
    set(program fuzz_${target})
    add_executable(${program} fuzz_${target}.cpp)
    target_link_options(${program} PRIVATE -fsanitize=fuzzer)
  else()
    set(program fuzz_replay_${target})
    add_executable(${program} fuzz_${target}.cpp $<TARGET_OBJECTS:fuzz_replay_main>)
    add_test(NAME fuzz_replay_${target}
             COMMAND ${program} ${fuzz_dir}/corpus/${target} --generated 2000
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(fuzz_replay_${target} PROPERTIES TIMEOUT 300 LABELS fuzz)
  endif()
  if(target MATCHES "^shape_")
    target_link_libraries(${program} PRIVATE ringjump_sim ringjump_warnings)
  else()
    target_link_libraries(${program} PRIVATE ringjump_sim ringjump_optim ringjump_warnings)
  endif()
  target_compile_definitions(${program} PRIVATE
    RINGJUMP_FUZZ_CHECKPOINT_PROBLEM="${fuzz_dir}/checkpoint-problem.json")
endforeach()
