# CMake glue for building the released CuraEngine (and its libArcus) from unmodified sources on
# Debian 12. Passed as CMAKE_PROJECT_TOP_LEVEL_INCLUDES, it installs a dependency provider that
# answers the engine's Conan-style find_package() calls with targets made from Debian packages and
# from the header-only sources unpacked beside the engine. Names it does not know fall through to
# CMake's own search (fmt, spdlog, Threads, ...).
#
# Inputs (cache variables set by installer/real-engine.sh):
#   MAAM_TP_SRC      folder holding the unpacked third-party sources
#   MAAM_ARCUS_LIB   the built libArcus 5.3 shared library (engine configure only)
#   MAAM_ARCUS_INCLUDE  its public headers
#   MAAM_GLUE_DIR    this folder (for the Scripta shim header)
#   MAAM_PROTO_OPT   optimisation flag for the generated plugin protocol code (-O0/-O1)
cmake_minimum_required(VERSION 3.24)  # dependency providers

foreach(_v MAAM_TP_SRC MAAM_GLUE_DIR)
  if(NOT IS_DIRECTORY "${${_v}}")
    message(FATAL_ERROR "debian_deps.cmake: ${_v} ('${${_v}}') is not a folder")
  endif()
endforeach()
if(NOT MAAM_PROTO_OPT)
  set(MAAM_PROTO_OPT -O0)
endif()

# --- What Conan's standardprojectsettings module gives the engine and libArcus -----------------
function(AssureOutOfSourceBuilds)
  if("${CMAKE_SOURCE_DIR}" STREQUAL "${CMAKE_BINARY_DIR}")
    message(FATAL_ERROR "build outside the source folder")
  endif()
endfunction()
function(use_threads target)
  find_package(Threads REQUIRED)
  target_link_libraries(${target} PUBLIC Threads::Threads)
endfunction()
# The engine is a test fixture here: no sanitizers, and its warnings are not ours to fix.
function(enable_sanitizers target)
endfunction()
function(set_project_warnings target)
  target_compile_options(${target} PRIVATE -w)
endfunction()

# Run when the top-level CMakeLists is done, on the targets it made.
function(_maam_after_project)
  # libArcus 5.3 gets a soname of its own: Debian's libArcus 4.13 (pulled in by python3-arcus)
  # is also called libArcus.so, and the engine must never load that one.
  if(TARGET Arcus)
    set_target_properties(Arcus PROPERTIES VERSION 5.3.0 SOVERSION 5.3)
  endif()
  # With CMAKE_UNITY_BUILD, Settings.cpp cannot share a batch: its explicit specialisations of
  # Settings::get come after other files of the batch instantiated them.
  if(TARGET _CuraEngine)
    set_source_files_properties(src/settings/Settings.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _maam_after_project)

# --- The plugin slot definitions: protoc + grpc_cpp_plugin, at a low optimisation level ---------
# The slots engine 5.5 includes; what they import is followed below. The other slot files of the
# definitions package are never included by the engine: not compiling them saves half the time.
set(MAAM_ENGINE_SLOT_PROTOS
  cura/plugins/v0/slot_id.proto
  cura/plugins/slots/handshake/v0/handshake.proto
  cura/plugins/slots/broadcast/v0/broadcast.proto
  cura/plugins/slots/simplify/v0/modify.proto
  cura/plugins/slots/postprocess/v0/modify.proto
  cura/plugins/slots/infill/v0/generate.proto
  cura/plugins/slots/gcode_paths/v0/modify.proto)

function(_maam_grpc_definitions)
  set(root "${MAAM_TP_SRC}/CuraEngine_grpc_definitions-0.1.0")
  set(protos)
  set(todo ${MAAM_ENGINE_SLOT_PROTOS})
  while(todo)
    list(POP_FRONT todo p)
    if(p IN_LIST protos)
      continue()
    endif()
    _maam_require_file("${root}/${p}" "plugin slot definitions")
    list(APPEND protos "${p}")
    file(STRINGS "${root}/${p}" imports REGEX "^import +\"cura/")
    foreach(line IN LISTS imports)
      string(REGEX REPLACE "^import +\"([^\"]+)\".*" "\\1" dep "${line}")
      list(APPEND todo "${dep}")
    endforeach()
  endwhile()
  set(out "${CMAKE_BINARY_DIR}/grpc_definitions")
  file(MAKE_DIRECTORY "${out}")
  find_program(MAAM_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
  set(srcs)
  foreach(p IN LISTS protos)
    string(REGEX REPLACE "\\.proto$" "" stem "${p}")
    set(gen "${out}/${stem}.pb.cc" "${out}/${stem}.pb.h" "${out}/${stem}.grpc.pb.cc" "${out}/${stem}.grpc.pb.h")
    add_custom_command(OUTPUT ${gen}
      COMMAND protobuf::protoc -I "${root}" --cpp_out "${out}" --grpc_out "${out}"
              --plugin=protoc-gen-grpc=${MAAM_GRPC_CPP_PLUGIN} "${p}"
      DEPENDS "${root}/${p}"
      COMMENT "protoc ${p}" VERBATIM)
    list(APPEND srcs "${out}/${stem}.pb.cc" "${out}/${stem}.grpc.pb.cc")
  endforeach()
  add_library(maam_curaengine_grpc_definitions STATIC ${srcs})
  # Generated code at -O3 takes longer than the engine; tests do not need it fast.
  target_compile_options(maam_curaengine_grpc_definitions PRIVATE ${MAAM_PROTO_OPT} -w)
  # protoc's file-level statics (file_default_instances, ...) collide when batched.
  set_target_properties(maam_curaengine_grpc_definitions PROPERTIES UNITY_BUILD OFF)
  target_include_directories(maam_curaengine_grpc_definitions PUBLIC "${out}")
  target_link_libraries(maam_curaengine_grpc_definitions PUBLIC gRPC::grpc++ protobuf::libprotobuf)
  add_library(curaengine_grpc_definitions::curaengine_grpc_definitions ALIAS maam_curaengine_grpc_definitions)
endfunction()

function(_maam_interface name)  # NAME INCLUDE_DIRS... : a header-only imported target
  add_library(${name} INTERFACE IMPORTED GLOBAL)
  set_target_properties(${name} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${ARGN}")
endfunction()

function(_maam_require_file path what)
  if(NOT EXISTS "${path}")
    message(FATAL_ERROR "${what}: ${path} not found")
  endif()
endfunction()

# --- The provider ------------------------------------------------------------------------------
macro(maam_provide_dependency method dep)
  # Calls made from inside the provider come back here: answer each name once, then let CMake's
  # own search run for the nested ones.
  if(NOT _maam_providing_${dep})
    set(_maam_providing_${dep} TRUE)
    set(_maam_handled_${dep} TRUE)
    if("${dep}" STREQUAL "standardprojectsettings")
      # functions defined above
    elseif("${dep}" STREQUAL "protobuf")
      find_package(Protobuf REQUIRED)  # FindProtobuf: protobuf::libprotobuf, protobuf_generate_cpp
    elseif("${dep}" STREQUAL "gRPC")
      find_package(gRPC CONFIG REQUIRED)
      if(NOT TARGET grpc::grpc)
        add_library(grpc::grpc INTERFACE IMPORTED GLOBAL)
        set_target_properties(grpc::grpc PROPERTIES INTERFACE_LINK_LIBRARIES gRPC::grpc++)
      endif()
    elseif("${dep}" STREQUAL "Boost")
      find_package(Boost 1.74 REQUIRED)
      if(NOT TARGET boost::boost)
        add_library(boost::boost INTERFACE IMPORTED GLOBAL)
        set_target_properties(boost::boost PROPERTIES INTERFACE_LINK_LIBRARIES Boost::headers)
      endif()
    elseif("${dep}" STREQUAL "asio-grpc")
      if(NOT TARGET asio-grpc::asio-grpc)
        find_package(Boost 1.74 REQUIRED)
        find_package(gRPC CONFIG REQUIRED)
        _maam_require_file("${MAAM_TP_SRC}/asio-grpc-2.6.0/src/agrpc/asio_grpc.hpp" "asio-grpc")
        _maam_interface(asio-grpc::asio-grpc "${MAAM_TP_SRC}/asio-grpc-2.6.0/src")
        # Boost.Asio backend; without AGRPC_USE_BOOST_CONTAINER it allocates through std::pmr.
        set_target_properties(asio-grpc::asio-grpc PROPERTIES
          INTERFACE_COMPILE_DEFINITIONS "AGRPC_BOOST_ASIO;BOOST_ASIO_NO_DEPRECATED;BOOST_ASIO_DISABLE_BOOST_COROUTINE"
          INTERFACE_LINK_LIBRARIES "Boost::headers;gRPC::grpc++")
      endif()
    elseif("${dep}" STREQUAL "curaengine_grpc_definitions")
      if(NOT TARGET curaengine_grpc_definitions::curaengine_grpc_definitions)
        find_package(Protobuf REQUIRED)
        find_package(gRPC CONFIG REQUIRED)
        _maam_grpc_definitions()
      endif()
    elseif("${dep}" STREQUAL "arcus")
      if(NOT TARGET arcus::arcus)
        find_package(Protobuf REQUIRED)
        _maam_require_file("${MAAM_ARCUS_LIB}" "libArcus 5.3 (built first by installer/real-engine.sh)")
        add_library(arcus::arcus SHARED IMPORTED GLOBAL)
        set_target_properties(arcus::arcus PROPERTIES
          IMPORTED_LOCATION "${MAAM_ARCUS_LIB}"
          IMPORTED_SONAME "libArcus.so.5.3"
          INTERFACE_INCLUDE_DIRECTORIES "${MAAM_ARCUS_INCLUDE}"
          INTERFACE_LINK_LIBRARIES protobuf::libprotobuf)
      endif()
    elseif("${dep}" STREQUAL "clipper")
      if(NOT TARGET clipper::clipper)
        find_library(MAAM_POLYCLIPPING polyclipping REQUIRED)  # Debian libpolyclipping-dev
        _maam_require_file("/usr/include/polyclipping/clipper.hpp" "clipper (libpolyclipping-dev)")
        add_library(clipper::clipper UNKNOWN IMPORTED GLOBAL)
        set_target_properties(clipper::clipper PROPERTIES IMPORTED_LOCATION "${MAAM_POLYCLIPPING}"
          INTERFACE_INCLUDE_DIRECTORIES "/usr/include")
      endif()
    elseif("${dep}" STREQUAL "RapidJSON")
      if(NOT TARGET rapidjson)
        _maam_require_file("/usr/include/rapidjson/document.h" "RapidJSON (rapidjson-dev)")
        _maam_interface(rapidjson "/usr/include")
      endif()
    elseif("${dep}" STREQUAL "stb")
      if(NOT TARGET stb::stb)
        # The engine compiles stb_image's implementation itself: headers only.
        _maam_require_file("/usr/include/stb/stb_image.h" "stb (libstb-dev)")
        _maam_interface(stb::stb "/usr/include/stb")
      endif()
    elseif("${dep}" STREQUAL "scripta")
      if(NOT TARGET scripta::scripta)
        _maam_require_file("${MAAM_TP_SRC}/Scripta_public-0.1.0/include/scripta/logger.h" "Scripta")
        # The shim folder first: it adds the names engine 5.5 uses to the published header.
        _maam_interface(scripta::scripta "${MAAM_GLUE_DIR}/include" "${MAAM_TP_SRC}/Scripta_public-0.1.0/include")
      endif()
    elseif("${dep}" STREQUAL "neargye-semver")
      if(NOT TARGET neargye-semver::neargye-semver)
        _maam_require_file("${MAAM_TP_SRC}/semver-0.3.0/include/semver.hpp" "neargye-semver")
        _maam_interface(neargye-semver::neargye-semver "${MAAM_TP_SRC}/semver-0.3.0/include")
      endif()
    else()
      set(_maam_handled_${dep} FALSE)  # CMake's own search
    endif()
    if(_maam_handled_${dep})
      set(${dep}_FOUND TRUE)
    endif()
    set(_maam_providing_${dep} FALSE)
  endif()
endmacro()

cmake_language(SET_DEPENDENCY_PROVIDER maam_provide_dependency SUPPORTED_METHODS FIND_PACKAGE)
