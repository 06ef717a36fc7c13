# Benchmarks (Google Benchmark and scripts); figures go to docs/PERFORMANCE.md.
file(GLOB HHV_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(HHV_BENCH_SOURCES)
  add_executable(hhv_bench ${HHV_BENCH_SOURCES})
  target_link_libraries(hhv_bench PRIVATE hhv_host benchmark::benchmark benchmark::benchmark_main)
endif()
