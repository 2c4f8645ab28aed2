# The vcan test (label vcan): SocketCAN for real under qemu (run_vcan_test.sh; prepare.sh installs
# qemu and busybox-static and caches the kernel). The guest program is linked statically. It is
# built whenever the static libraries are there (RIGMPC_STATIC_TESTS=ON insists on it), but not in
# sanitizer or fuzzer builds (those cannot link statically); otherwise the test reports itself skipped.
set(runner ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_test.sh)
find_library(RIGMPC_YAML_CPP_STATIC NAMES libyaml-cpp.a)
if(RIGMPC_STATIC_TESTS AND NOT RIGMPC_YAML_CPP_STATIC)
  message(FATAL_ERROR "RIGMPC_STATIC_TESTS needs the static libyaml-cpp.a (Debian: libyaml-cpp-dev)")
endif()
if(RIGMPC_YAML_CPP_STATIC AND NOT RIGMPC_SANITIZE AND NOT RIGMPC_FUZZ)
  # io and the parts of model it uses, compiled again for the static binary (the libraries link
  # yaml-cpp's shared object).
  set(io_sources)
  foreach(f codec io_config transport can_plant rig_node run_log)
    list(APPEND io_sources ${PROJECT_SOURCE_DIR}/io/src/${f}.cpp)
  endforeach()
  add_executable(vcan_selftest guest/vcan_selftest.cpp ${io_sources}
    ${PROJECT_SOURCE_DIR}/model/src/emulator.cpp
    ${PROJECT_SOURCE_DIR}/model/src/emulator_config.cpp
    ${PROJECT_SOURCE_DIR}/model/src/yaml_node.cpp)
  target_include_directories(vcan_selftest PRIVATE ${PROJECT_SOURCE_DIR}/io/include ${PROJECT_SOURCE_DIR}/model/include)
  target_link_libraries(vcan_selftest PRIVATE Eigen3::Eigen ${RIGMPC_YAML_CPP_STATIC} Threads::Threads)
  target_link_options(vcan_selftest PRIVATE -static)
  # qemu's software CPU has no AVX-512: build for the baseline, whatever RIGMPC_NATIVE says.
  target_compile_options(vcan_selftest PRIVATE -march=x86-64 -mtune=generic)
  add_test(NAME vcan COMMAND ${runner} $<TARGET_FILE:vcan_selftest>)
else()
  add_test(NAME vcan COMMAND ${runner} --not-built)
endif()
set_tests_properties(vcan PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 400)
