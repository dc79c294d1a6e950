# Plugin tests: their own binary (it links gRPC) and the end-to-end cases through maam-host.
find_package(GTest REQUIRED)
include(GoogleTest)
find_package(Python3 COMPONENTS Interpreter REQUIRED)

add_executable(maam_plugin_tests plugin_test.cpp ${PROJECT_SOURCE_DIR}/plugin/host/semver_range.cpp)
target_include_directories(maam_plugin_tests PRIVATE ${PROJECT_SOURCE_DIR}/plugin/host)
target_link_libraries(maam_plugin_tests PRIVATE maam_plugin_core maam_warnings GTest::gtest GTest::gtest_main fmt::fmt
  nlohmann_json::nlohmann_json)
target_compile_definitions(maam_plugin_tests PRIVATE MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(maam_plugin_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
  TEST_PREFIX "plugin.")

# maam-plugin as a process under faults (its own process per test case).
add_executable(maam_plugin_faults_tests plugin_faults_test.cpp ${PROJECT_SOURCE_DIR}/plugin/host/local_plugin.cpp)
target_include_directories(maam_plugin_faults_tests PRIVATE ${PROJECT_SOURCE_DIR}/plugin/host)
target_link_libraries(maam_plugin_faults_tests PRIVATE maam::proto maam_warnings GTest::gtest GTest::gtest_main fmt::fmt)
target_compile_definitions(maam_plugin_faults_tests PRIVATE MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MAAM_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(maam_plugin_faults_tests maam-plugin)
math(EXPR MAAM_HOST_TEST_TIMEOUT "300 * ${MAAM_TEST_TIMEOUT_SCALE}")
gtest_discover_tests(maam_plugin_faults_tests WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
  TEST_PREFIX "faults." PROPERTIES TIMEOUT ${MAAM_HOST_TEST_TIMEOUT})

foreach(case orders passthrough renamed_keys big_body answer_too_big interleaved robust listen simple_curve soak)
  add_test(NAME host.${case}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/host_e2e.sh ${case} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
            ${PROJECT_SOURCE_DIR}/../shared)
  set_tests_properties(host.${case} PROPERTIES TIMEOUT ${MAAM_HOST_TEST_TIMEOUT} SKIP_REGULAR_EXPRESSION "^SKIP:")
endforeach()
set_tests_properties(host.listen PROPERTIES RUN_SERIAL TRUE)
