# libFuzzer targets (RIGMPC_FUZZ=ON, clang; scripts/fuzz.sh configures and runs them). Each fuzzer
# gets a CTest test (label `fuzz`) that first replays its regression inputs (fuzz/regressions/NAME)
# and then fuzzes for RIGMPC_FUZZ_SECONDS from the seed corpus (config/ and its scenarios).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RIGMPC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()
set(RIGMPC_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzzer runs in its CTest test")

rigmpc_all_libraries(libs)
foreach(name config scenario codec)
  add_executable(fuzz_${name} ${name}_fuzzer.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${libs})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  add_test(NAME fuzz_${name}_regressions
           COMMAND ${CMAKE_COMMAND} -DFUZZER=$<TARGET_FILE:fuzz_${name}> -DDIR=${regressions}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/replay.cmake)
  add_test(NAME fuzz_${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${name}> ${name}
                   ${corpus} ${PROJECT_SOURCE_DIR} ${RIGMPC_FUZZ_SECONDS})
  set_tests_properties(fuzz_${name}_regressions fuzz_${name} PROPERTIES LABELS fuzz)
  set_tests_properties(fuzz_${name} PROPERTIES TIMEOUT 300 DEPENDS fuzz_${name}_regressions)
endforeach()
