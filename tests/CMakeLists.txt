find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary over unit, property, end-to-end and reference-data tests.
file(GLOB_RECURSE MAAM_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/property/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/reference/*.cpp)
add_executable(maam_tests ${MAAM_TEST_SOURCES})
target_link_libraries(maam_tests PRIVATE maam::planner maam_warnings GTest::gtest GTest::gtest_main fmt::fmt
  nlohmann_json::nlohmann_json)
# The planner's internal headers too, for the pieces tested on their own (the worker pool).
target_include_directories(maam_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/planner/src)
target_compile_definitions(maam_tests PRIVATE
  MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MAAM_BINARY_DIR="${PROJECT_BINARY_DIR}"
  MAAM_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
gtest_discover_tests(maam_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)

# The planner's stages include only what their READMEs allow.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME layout.stage_includes
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_stage_includes.py ${PROJECT_SOURCE_DIR}/planner)
set_tests_properties(layout.stage_includes PROPERTIES PASS_REGULAR_EXPRESSION ", 0 not allowed")

# The executor's reading of a machine G-code file per line, for the LinuxCNC simulation tests.
add_executable(maam-gcode-lines linuxcnc/gcode_lines.cpp)
target_link_libraries(maam-gcode-lines PRIVATE maam::planner maam_warnings CLI11::CLI11)

math(EXPR MAAM_LONG_TEST_TIMEOUT "900 * ${MAAM_TEST_TIMEOUT_SCALE}")

# LinuxCNC's own interpreter reads every LinuxCNC profile's G-code as written.
add_test(NAME linuxcnc.rs274_accepts_every_profile
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/linuxcnc/rs274_check.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${PROJECT_SOURCE_DIR}/../shared)
set_tests_properties(linuxcnc.rs274_accepts_every_profile PROPERTIES
  LABELS linuxcnc TIMEOUT ${MAAM_LONG_TEST_TIMEOUT} SKIP_REGULAR_EXPRESSION "^SKIP:" PASS_REGULAR_EXPRESSION "rs274 accepted [0-9]+ files")

# One short slice under LinuxCNC's simulation, sampled every servo period, against the executor's
# model of its trajectory planner.
add_test(NAME linuxcnc.simulated_slice
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/linuxcnc/sim_check.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(linuxcnc.simulated_slice PROPERTIES
  LABELS linuxcnc TIMEOUT ${MAAM_LONG_TEST_TIMEOUT} SKIP_REGULAR_EXPRESSION "^SKIP:" PASS_REGULAR_EXPRESSION "simulated 2 profiles")

# The HTML plan report in a real browser: Debian's chromium, headless (installer/setup.sh test).
add_test(NAME browser.sample_report_page
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/browser/sample_page_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(browser.sample_report_page PROPERTIES
  LABELS browser TIMEOUT 600 SKIP_REGULAR_EXPRESSION "^SKIP:" PASS_REGULAR_EXPRESSION "browser: 2 pages checked")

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

# The progress line: on a terminal (script(1) gives the run one), not with --quiet, never in a pipe.
set(MAAM_PROGRESS_RUN "$<TARGET_FILE:maam-plan> --input ${MAAM_SAMPLE_DIR}/waypoint --no-collision --output ${PROJECT_BINARY_DIR}/progress.gcode")
add_test(NAME cli.progress_on_a_terminal COMMAND script -qec "${MAAM_PROGRESS_RUN}" /dev/null)
set_tests_properties(cli.progress_on_a_terminal PROPERTIES PASS_REGULAR_EXPRESSION "maam-plan: planning +[0-9]+%")
add_test(NAME cli.progress_quiet_on_a_terminal COMMAND script -qec "${MAAM_PROGRESS_RUN} --quiet" /dev/null)
set_tests_properties(cli.progress_quiet_on_a_terminal PROPERTIES
  PASS_REGULAR_EXPRESSION "16240 waypoints read" FAIL_REGULAR_EXPRESSION "maam-plan: planning")
add_test(NAME cli.no_progress_in_a_pipe COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --no-collision
  --output ${PROJECT_BINARY_DIR}/progress_pipe.gcode)
set_tests_properties(cli.no_progress_in_a_pipe PROPERTIES
  PASS_REGULAR_EXPRESSION "16240 waypoints read" FAIL_REGULAR_EXPRESSION "maam-plan: planning")

# maam-profile: every shipped profile validates; a broken one fails naming the field; show and render.
file(GLOB MAAM_SHIPPED_PROFILES ${PROJECT_SOURCE_DIR}/machine_profiles/*.json)
add_test(NAME cli.profile_validate_shipped COMMAND maam-profile validate ${MAAM_SHIPPED_PROFILES})
set_tests_properties(cli.profile_validate_shipped PROPERTIES PASS_REGULAR_EXPRESSION "linuxcnc_tcp_trunnion_ac.json: valid")
file(WRITE ${PROJECT_BINARY_DIR}/broken_profile.json "{\"schema_version\": 1, \"name\": \"broken\", \"kinematics\": 3}")
add_test(NAME cli.profile_validate_broken
  COMMAND maam-profile validate ${PROJECT_SOURCE_DIR}/machine_profiles/reference_platform_bc.json ${PROJECT_BINARY_DIR}/broken_profile.json)
set_tests_properties(cli.profile_validate_broken PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.profile_validate_broken_message COMMAND maam-profile validate ${PROJECT_BINARY_DIR}/broken_profile.json)
set_tests_properties(cli.profile_validate_broken_message PROPERTIES
  PASS_REGULAR_EXPRESSION "broken_profile.json: /kinematics: .*\n.*broken_profile.json: /tools: ")
add_test(NAME cli.profile_show COMMAND maam-profile show marlin_head_ca_limited WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.profile_show PROPERTIES
  PASS_REGULAR_EXPRESSION "tip-speed range: \\[1, 25\\] mm/s.*workspace.*singular cone: half angle 6 deg")
add_test(NAME cli.profile_render_svg
  COMMAND maam-profile render rrf_table_c_head_a --output ${PROJECT_BINARY_DIR}/rrf.svg --pose U=45,V=30,Z=60
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.profile_render_svg PROPERTIES PASS_REGULAR_EXPRESSION "wrote .*rrf.svg")
add_test(NAME cli.profile_render_bad_pose
  COMMAND maam-profile render rrf_table_c_head_a --output ${PROJECT_BINARY_DIR}/rrf.svg --pose B=30
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.profile_render_bad_pose PROPERTIES PASS_REGULAR_EXPRESSION "no axis B; its axes are XYZUV")

# The bundled sample plans on each shipped machine from the command line.
foreach(machine reference_platform_bc linuxcnc_table_c_head_b head_cb_rs274 trunnion_ac_linuxcnc
        rrf_table_c_head_a marlin_head_ca_limited linuxcnc_tcp_trunnion_ac)
  add_test(NAME cli.sample_on_${machine}
    COMMAND maam-plan --input ${MAAM_SAMPLE_DIR}/waypoint --machine ${machine}
            --output ${PROJECT_BINARY_DIR}/sample_${machine}.gcode --report ${PROJECT_BINARY_DIR}/sample_${machine}.json
            --no-collision
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.sample_on_${machine} PROPERTIES PASS_REGULAR_EXPRESSION "16240 waypoints read, 16240 printed")
endforeach()
