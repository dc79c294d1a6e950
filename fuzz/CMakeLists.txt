# libFuzzer targets (clang only): configure with -DMAAM_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++,
# or run installer/fuzz.sh.
foreach(target gcode_executor_fuzz machine_profile_fuzz waypoint_reader_fuzz toolpath_gcode_converter_fuzz
               obj_mesh_fuzz plugin_wire_fuzz)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE maam::planner maam_warnings)
  target_compile_definitions(${target} PRIVATE MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# The slicer plugin's wire messages: the plugin's own library (generated protobuf code included).
target_link_libraries(plugin_wire_fuzz PRIVATE maam_plugin_core)
# OBJ meshes: our reader around Debian's tinyobjloader, which stays the system's (uninstrumented)
# library: Debian-packaged libraries are not rebuilt from source here.
