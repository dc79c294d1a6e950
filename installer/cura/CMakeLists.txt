# The Cura package: package.json + files/plugins/maam/{plugin.json, __init__.py, settings,
# maam-plugin, machine_profiles/}, zipped as maam-<version>.curapackage.
set(MAAM_CURA_STAGE ${CMAKE_CURRENT_BINARY_DIR}/stage)
set(MAAM_CURAPACKAGE ${PROJECT_BINARY_DIR}/maam-${PROJECT_VERSION}.curapackage)
set(MAAM_CURA_FILES plugin.json __init__.py maam_settings.def.json)
add_custom_command(OUTPUT ${MAAM_CURAPACKAGE}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${MAAM_CURA_STAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MAAM_CURA_STAGE}/files/plugins/maam
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/maam/package.json ${MAAM_CURA_STAGE}/
  COMMAND ${CMAKE_COMMAND} -E copy ${MAAM_CURA_FILES} ${MAAM_CURA_STAGE}/files/plugins/maam/
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:maam-plugin> ${MAAM_CURA_STAGE}/files/plugins/maam/
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/machine_profiles
          ${MAAM_CURA_STAGE}/files/plugins/maam/machine_profiles
  COMMAND ${CMAKE_COMMAND} -E chdir ${MAAM_CURA_STAGE} ${CMAKE_COMMAND} -E tar cf ${MAAM_CURAPACKAGE} --format=zip
          package.json files
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/maam
  DEPENDS maam-plugin ${CMAKE_CURRENT_SOURCE_DIR}/maam/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/maam/plugin.json ${CMAKE_CURRENT_SOURCE_DIR}/maam/__init__.py
          ${CMAKE_CURRENT_SOURCE_DIR}/maam/maam_settings.def.json
  COMMENT "Packing maam-${PROJECT_VERSION}.curapackage")
add_custom_target(curapackage ALL DEPENDS ${MAAM_CURAPACKAGE})

if(MAAM_BUILD_TESTS)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_test(NAME cura.package_is_valid
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_package.py ${MAAM_CURAPACKAGE}
            ${PROJECT_SOURCE_DIR}/machine_profiles)
  add_test(NAME cura.registration_follows_binary_and_checkbox
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/cura/backend_plugin_test.py ${CMAKE_CURRENT_SOURCE_DIR}/maam)
endif()
