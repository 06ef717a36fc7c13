# Host builds of the vector runner (the same source as the Cortex-M4F image's): build/bin/
# hhv_vector_runner with Real=float (what the MCU runs) and hhv_vector_runner_double.
set(HHV_VECTOR_RUNNER_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/vector_runner.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/runner_platform_host.cpp)

foreach(real float double)
  if(real STREQUAL "float")
    set(target hhv_vector_runner)
  else()
    set(target hhv_vector_runner_${real})
  endif()
  add_executable(${target} ${HHV_VECTOR_RUNNER_SOURCES})
  target_compile_features(${target} PRIVATE cxx_std_17)
  target_compile_definitions(${target} PRIVATE HHV_RUNNER_REAL=${real})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE hhv::firmware)
  hhv_warnings(${target})
  hhv_firmware_flags(${target})
endforeach()

# Unit tests of the runner's text layer (hex floats, numbers, frames, records, modes) against
# glibc, and of the controller workload's lines (host platform: lines go to stdout).
find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(hhv_mcu_text_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_runner_text.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/runner_platform_host.cpp)
target_compile_features(hhv_mcu_text_tests PRIVATE cxx_std_17)
target_include_directories(hhv_mcu_text_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hhv_mcu_text_tests PRIVATE hhv::firmware GTest::gtest_main)
hhv_warnings(hhv_mcu_text_tests)
gtest_discover_tests(hhv_mcu_text_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX mcu.)
