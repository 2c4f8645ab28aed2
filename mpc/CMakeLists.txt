# The condensed MPC and its QP solvers (docs/design.md, "Layout"). Sources are globbed from src/.
# The sparse backend (qp_sparse.hpp) factors with SuiteSparse's LDL, ordered by AMD. Debian 12's
# libsuitesparse-dev ships no CMake package for them, so they are found as plain libraries.
find_path(SUITESPARSE_INCLUDE_DIR ldl.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(SUITESPARSE_LDL_LIBRARY ldl REQUIRED)
find_library(SUITESPARSE_AMD_LIBRARY amd REQUIRED)
find_library(SUITESPARSE_CONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(rigmpc_suitesparse INTERFACE)
target_include_directories(rigmpc_suitesparse SYSTEM INTERFACE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(rigmpc_suitesparse INTERFACE ${SUITESPARSE_LDL_LIBRARY} ${SUITESPARSE_AMD_LIBRARY}
                      ${SUITESPARSE_CONFIG_LIBRARY})
rigmpc_library(mpc DEPS rigmpc_model Eigen3::Eigen PkgConfig::IPOPT rigmpc_suitesparse)
# `#pragma omp simd` in the dense solver's kernels (reductions over a few short rows, vectorized
# without -ffast-math); only the pragma, no OpenMP runtime.
target_compile_options(rigmpc_mpc PRIVATE -fopenmp-simd)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # Instrumented (sanitizer, fuzzer) builds may leave those loops scalar, which clang reports.
  target_compile_options(rigmpc_mpc PRIVATE -Wno-pass-failed)
endif()
