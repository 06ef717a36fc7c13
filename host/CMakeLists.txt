# Host side (C++20): the CAN buses, the plant simulator, the simulation runners and `hhv`.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(hhv_host STATIC)
target_compile_features(hhv_host PUBLIC cxx_std_20)
target_include_directories(hhv_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hhv_host PUBLIC hhv::firmware Eigen3::Eigen nlohmann_json::nlohmann_json)
file(GLOB HHV_HOST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/can/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/plant/*.cpp)
target_sources(hhv_host PRIVATE ${HHV_HOST_SOURCES})
hhv_warnings(hhv_host)

file(GLOB HHV_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/hhv/*.cpp)
add_executable(hhv ${HHV_APP_SOURCES})
target_link_libraries(hhv PRIVATE hhv_host CLI11::CLI11)
hhv_warnings(hhv)
