# Real slices through the released CuraEngine 5.5.0 (built from ../shared/third_party by
# installer/real-engine.sh) and maam-plugin. Label real_engine; every case skips with "SKIP:"
# where the third-party folder is absent.
set(MAAM_REAL_ENGINE_ENV "MAAM_BUILD_DIR=${PROJECT_BINARY_DIR}")

# Builds the engine, or reuses it when its inputs are unchanged (installer/setup.sh test has
# normally built it already, so this is a check of the stamp). It passes where the third-party
# folder is absent (a skipped setup would mark the cases failed instead of skipped).
add_test(NAME real_engine.build COMMAND ${PROJECT_SOURCE_DIR}/installer/real-engine.sh build)
set_tests_properties(real_engine.build PROPERTIES FIXTURES_SETUP real_engine LABELS real_engine TIMEOUT 3600
  ENVIRONMENT "${MAAM_REAL_ENGINE_ENV}")

math(EXPR MAAM_REAL_ENGINE_TIMEOUT "1200 * ${MAAM_TEST_TIMEOUT_SCALE}")
foreach(case cube cylinder overhangs)
  add_test(NAME real_engine.${case}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/real_engine_test.sh ${case} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(real_engine.${case} PROPERTIES FIXTURES_REQUIRED real_engine LABELS real_engine
    TIMEOUT ${MAAM_REAL_ENGINE_TIMEOUT} SKIP_REGULAR_EXPRESSION "^SKIP:" ENVIRONMENT "${MAAM_REAL_ENGINE_ENV}")
endforeach()

# The frontend's own checks (no engine needed).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME real_engine.frontend_checks COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/frontend_test.py)
