# The vcan test (label vcan): SocketCAN for real under qemu (run_vcan_test.sh; prepare.sh installs
# qemu and busybox-static and caches the kernel): the guest self-test, then the commissioning chain
# with rigmpc itself (guest/commissioning.sh). The guest program is linked statically. It is
# built whenever the static libraries are there (RIGMPC_STATIC_TESTS=ON insists on it), but not in
# sanitizer or fuzzer builds (those cannot link statically); otherwise the test reports itself skipped.
set(runner ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_test.sh)
find_library(RIGMPC_YAML_CPP_STATIC NAMES libyaml-cpp.a)
if(RIGMPC_STATIC_TESTS AND NOT RIGMPC_YAML_CPP_STATIC)
  message(FATAL_ERROR "RIGMPC_STATIC_TESTS needs the static libyaml-cpp.a (Debian: libyaml-cpp-dev)")
endif()
if(RIGMPC_YAML_CPP_STATIC AND NOT RIGMPC_SANITIZE AND NOT RIGMPC_FUZZ)
  # io and model compiled again, into a static archive of their own (the libraries link yaml-cpp's
  # shared object and may be built for this CPU); the linker takes only the objects the guest uses.
  file(GLOB vcan_lib_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/io/src/*.cpp ${PROJECT_SOURCE_DIR}/model/src/*.cpp)
  add_library(rigmpc_vcan_guest_libs STATIC EXCLUDE_FROM_ALL ${vcan_lib_sources})
  target_include_directories(rigmpc_vcan_guest_libs PUBLIC ${PROJECT_SOURCE_DIR}/io/include ${PROJECT_SOURCE_DIR}/model/include)
  target_link_libraries(rigmpc_vcan_guest_libs PUBLIC Eigen3::Eigen)
  # qemu's software CPU has no AVX-512: build for the baseline, whatever RIGMPC_NATIVE says.
  target_compile_options(rigmpc_vcan_guest_libs PRIVATE -march=x86-64 -mtune=generic)
  add_executable(vcan_selftest guest/vcan_selftest.cpp)
  target_link_libraries(vcan_selftest PRIVATE rigmpc_vcan_guest_libs ${RIGMPC_YAML_CPP_STATIC} Threads::Threads)
  target_link_options(vcan_selftest PRIVATE -static)
  target_compile_options(vcan_selftest PRIVATE -march=x86-64 -mtune=generic)
  if(RIGMPC_NATIVE)
    # A binary for this CPU may not run on qemu's: the commissioning chain needs the portable one.
    add_test(NAME vcan COMMAND ${runner} $<TARGET_FILE:vcan_selftest>)
  else()
    add_test(NAME vcan COMMAND ${runner} $<TARGET_FILE:vcan_selftest> $<TARGET_FILE:rigmpc> ${PROJECT_SOURCE_DIR}/config)
  endif()
else()
  add_test(NAME vcan COMMAND ${runner} --not-built)
endif()
set_tests_properties(vcan PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 400)
