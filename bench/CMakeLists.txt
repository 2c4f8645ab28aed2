# All benchmarks in one Google Benchmark executable; run with --benchmark_format=json.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(bench_sources AND RIGMPC_BUILD_BENCHMARKS)
  rigmpc_all_libraries(libs)
  add_executable(rigmpc_bench ${bench_sources})
  target_compile_definitions(rigmpc_bench PRIVATE RIGMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(rigmpc_bench PRIVATE ${libs} benchmark::benchmark benchmark::benchmark_main Threads::Threads)
endif()
