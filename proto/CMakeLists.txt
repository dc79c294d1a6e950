# Generated protobuf and gRPC code in its own target, built without the project's warning set.
set(MAAM_PROTO_FILES
  cura/plugins/v0/slot_id.proto
  cura/plugins/slots/handshake/v0/handshake.proto
  cura/plugins/slots/broadcast/v0/broadcast.proto
  cura/plugins/slots/postprocess/v0/modify.proto
  cura/plugins/v0/point3d.proto
  cura/plugins/v0/polygons.proto
  cura/plugins/v0/gcodepath.proto
  cura/plugins/slots/gcode_paths/v0/modify.proto
  maam/plugins/slots/multiaxis/v0/multiaxis.proto)
set(MAAM_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${MAAM_PROTO_OUT})
set(MAAM_PROTO_SOURCES)
foreach(proto ${MAAM_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs ${MAAM_PROTO_OUT}/${stem}.pb.cc ${MAAM_PROTO_OUT}/${stem}.pb.h
           ${MAAM_PROTO_OUT}/${stem}.grpc.pb.cc ${MAAM_PROTO_OUT}/${stem}.grpc.pb.h)
  add_custom_command(OUTPUT ${outs}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${MAAM_PROTO_OUT}
            --grpc_out=${MAAM_PROTO_OUT} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${proto}")
  list(APPEND MAAM_PROTO_SOURCES ${MAAM_PROTO_OUT}/${stem}.pb.cc ${MAAM_PROTO_OUT}/${stem}.grpc.pb.cc)
endforeach()
add_library(maam_proto STATIC ${MAAM_PROTO_SOURCES})
add_library(maam::proto ALIAS maam_proto)
target_include_directories(maam_proto SYSTEM PUBLIC ${MAAM_PROTO_OUT})
target_link_libraries(maam_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
