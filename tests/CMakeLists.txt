find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (fixture generators live in the planner's fixtures module).
file(GLOB MAAM_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/property/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/*.cpp)
add_executable(maam_tests ${MAAM_TEST_SOURCES})
target_link_libraries(maam_tests PRIVATE maam::planner maam_warnings GTest::gtest GTest::gtest_main fmt::fmt
  nlohmann_json::nlohmann_json)
target_include_directories(maam_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/e2e)
target_compile_definitions(maam_tests PRIVATE
  MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MAAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MAAM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(maam_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
