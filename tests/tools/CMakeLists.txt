# Test tools: hhv_codec_probe (the JSON-lines front of the generated CAN codec, driven by
# tests/python/test_dbc_codec.py) and a compile check of the codec under the firmware rules.
find_package(nlohmann_json 3 REQUIRED)
add_executable(hhv_codec_probe codec_probe.cpp)
target_link_libraries(hhv_codec_probe PRIVATE hhv::firmware nlohmann_json::nlohmann_json)
target_compile_features(hhv_codec_probe PRIVATE cxx_std_20)
hhv_warnings(hhv_codec_probe)

# The codec headers must build as C++17 without exceptions or RTTI, for float and double.
add_library(hhv_can_firmware_check OBJECT firmware_codec_check.cpp)
target_link_libraries(hhv_can_firmware_check PRIVATE hhv::firmware)
set_target_properties(hhv_can_firmware_check PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON
                      CXX_EXTENSIONS OFF)
hhv_warnings(hhv_can_firmware_check)
hhv_firmware_flags(hhv_can_firmware_check)

# Speed of the codec (figures in docs/can-contract.md); built only when Google Benchmark is there.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(hhv_can_codec_bench can_codec_bench.cpp)
  target_link_libraries(hhv_can_codec_bench PRIVATE hhv::firmware benchmark::benchmark_main)
  target_compile_features(hhv_can_codec_bench PRIVATE cxx_std_20)
  hhv_warnings(hhv_can_codec_bench)
endif()
