# libFuzzer targets (clang only): configure with -DMAAM_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++,
# or run installer/fuzz.sh.
foreach(target gcode_executor_fuzz machine_profile_fuzz waypoint_reader_fuzz)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE maam::planner maam_warnings)
  target_compile_definitions(${target} PRIVATE MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
