# The slicer-side server and its host emulator: the only code that sees generated protobuf headers.
add_library(maam_plugin_core STATIC plugin_settings.cpp slice_session.cpp converters.cpp services.cpp)
target_include_directories(maam_plugin_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(maam_plugin_core PUBLIC maam::planner maam::proto PRIVATE maam_warnings fmt::fmt
  nlohmann_json::nlohmann_json)

add_executable(maam-plugin maam_plugin.cpp)
target_link_libraries(maam-plugin PRIVATE maam_plugin_core maam_warnings CLI11::CLI11 fmt::fmt
  nlohmann_json::nlohmann_json)
install(TARGETS maam-plugin RUNTIME DESTINATION bin)

add_executable(maam-host host/maam_host.cpp host/semver_range.cpp host/local_plugin.cpp)
target_include_directories(maam-host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host)
target_link_libraries(maam-host PRIVATE maam::proto maam_warnings CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

# Reference waypoint folders into the part-frame tool-vector dialect, to run the chain by hand.
add_executable(maam-to-dialect tools/maam_to_dialect.cpp)
target_link_libraries(maam-to-dialect PRIVATE maam::planner maam_warnings CLI11::CLI11 fmt::fmt)
