file(GLOB MAAM_PLANNER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(maam_planner ${MAAM_PLANNER_SOURCES})
add_library(maam::planner ALIAS maam_planner)
target_include_directories(maam_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(maam_planner
  PUBLIC Eigen3::Eigen
  PRIVATE maam_warnings embree nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader_double fmt::fmt
          Threads::Threads)
target_compile_definitions(maam_planner PRIVATE
  MAAM_VERSION="${PROJECT_VERSION}" MAAM_DATA_DIR="${MAAM_DATA_DIR}")

add_executable(maam-plan cli/maam_plan.cpp)
target_link_libraries(maam-plan PRIVATE maam::planner maam_warnings CLI11::CLI11 fmt::fmt)
install(TARGETS maam-plan RUNTIME DESTINATION bin)
