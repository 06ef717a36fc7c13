# Benchmarks (Google Benchmark and scripts); figures go to docs/PERFORMANCE.md.
file(GLOB HHV_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
if(HHV_BENCH_SOURCES)
  add_executable(hhv_bench ${HHV_BENCH_SOURCES})
  target_link_libraries(hhv_bench PRIVATE hhv_host benchmark::benchmark benchmark::benchmark_main)
endif()

# Raw-socket CAN ping-pong, the baseline of bench/vcan_roundtrip.sh (plant⇄ecu round trips on vcan).
add_executable(vcan_pingpong ${CMAKE_CURRENT_SOURCE_DIR}/vcan_pingpong.cpp)
hhv_warnings(vcan_pingpong)

# Deterministic cost counter (evaluations, and instructions under callgrind) of the α̂m choosers.
find_package(CLI11 REQUIRED)
add_executable(hhv_optimiser_cost ${CMAKE_CURRENT_SOURCE_DIR}/optimiser_cost.cpp)
target_link_libraries(hhv_optimiser_cost PRIVATE hhv_host CLI11::CLI11)
hhv_warnings(hhv_optimiser_cost)

# CI gate: callgrind instructions per controller step and per optimiser choice over NYCC + HWFET
# may not rise more than 10 % above bench/baseline.json (refresh: bench/instruction_counts.py).
find_program(HHV_VALGRIND valgrind)
if(HHV_VALGRIND)
  add_test(NAME bench.instruction_gate
    COMMAND ${HHV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/instruction_counts.py gate
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(bench.instruction_gate PROPERTIES TIMEOUT 120 LABELS no-asan ENVIRONMENT
    "HHV_BIN=${CMAKE_BINARY_DIR}/bin;HHV_SHARED_DIR=${HHV_SHARED_DIR}")
endif()
