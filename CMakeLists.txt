cmake_minimum_required(VERSION 3.25)
# The version lives in VERSION (one line): `rigmpc --version` and the package both read it.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION RIGMPC_VERSION LIMIT_COUNT 1)
project(rigmpc VERSION ${RIGMPC_VERSION} LANGUAGES CXX)
include(GNUInstallDirs)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RIGMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIGMPC_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(RIGMPC_NATIVE "Optimize for this machine's CPU (-march=native): AVX for Eigen's kernels, a binary
       that may not run on another x86-64" OFF)
option(RIGMPC_WERROR "Treat compiler warnings as errors (CI's sanitizer tree)" OFF)
option(RIGMPC_STATIC_TESTS "Link the vcan test binaries statically (for the qemu initramfs)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(RIGMPC_WERROR)
  add_compile_options(-Werror)
endif()
if(RIGMPC_NATIVE)
  add_compile_options(-march=native)
endif()
if(RIGMPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RIGMPC_FUZZ)
  # Coverage instrumentation for every library the fuzzers link; fuzz/ adds libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Boost REQUIRED COMPONENTS iostreams filesystem)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(SuiteSparse QUIET COMPONENTS CHOLMOD)
find_program(GNUPLOT_EXECUTABLE gnuplot REQUIRED)

include(cmake/RigmpcLibrary.cmake)

# One library per folder, in dependency order (docs/design.md, "Layout"), once a folder holds code.
foreach(area model estimator mpc io control console)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# bench/ holds the closed-loop harness library (used by app and tests) and the benchmarks.
add_subdirectory(bench)
add_subdirectory(app)
add_subdirectory(tools)

include(cmake/RigmpcPackage.cmake)

enable_testing()
add_subdirectory(tests)
if(RIGMPC_FUZZ)
  add_subdirectory(fuzz)
endif()
