find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary over unit, property, end-to-end and reference-data tests.
file(GLOB MAAM_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/property/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/*.cpp)
add_executable(maam_tests ${MAAM_TEST_SOURCES})
target_link_libraries(maam_tests PRIVATE maam::planner maam_warnings GTest::gtest GTest::gtest_main fmt::fmt
  nlohmann_json::nlohmann_json)
target_include_directories(maam_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(maam_tests PRIVATE
  MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MAAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MAAM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(maam_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

# The command line itself: the bundled sample end to end, and clear errors for bad invocations.
add_test(NAME cli.sample_end_to_end
  COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --machine reference_platform_bc
          --output ${PROJECT_BINARY_DIR}/cli_sample.gcode --report ${PROJECT_BINARY_DIR}/cli_sample.json --no-collision
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.sample_end_to_end PROPERTIES
  PASS_REGULAR_EXPRESSION "16240 waypoints read, 16240 printed")
add_test(NAME cli.missing_input_folder
  COMMAND maam-plan --input ${PROJECT_BINARY_DIR}/no_such_model/waypoint --output ${PROJECT_BINARY_DIR}/x.gcode --no-collision
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.missing_input_folder PROPERTIES PASS_REGULAR_EXPRESSION "error: .*no_such_model")
add_test(NAME cli.collision_on_by_default
  COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --output ${PROJECT_BINARY_DIR}/cli_collision.gcode
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.collision_on_by_default PROPERTIES PASS_REGULAR_EXPRESSION "16240 waypoints read, 16240 printed")
add_test(NAME cli.unknown_machine
  COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --machine no_such_machine --output ${PROJECT_BINARY_DIR}/x.gcode --no-collision
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.unknown_machine PROPERTIES PASS_REGULAR_EXPRESSION "error: .*no_such_machine")
add_test(NAME cli.missing_output COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --no-collision)
set_tests_properties(cli.missing_output PROPERTIES PASS_REGULAR_EXPRESSION "--output is required")
