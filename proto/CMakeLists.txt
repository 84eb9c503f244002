# Generates C++ for the public API (proto/binpick/v1/*.proto) into binpick_proto.
file(GLOB BINPICK_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/binpick/v1/*.proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
set(PROTO_SRCS)
foreach(proto ${BINPICK_PROTOS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${proto})
  string(REGEX REPLACE "\\.proto$" "" base ${rel})
  set(outs ${GEN_DIR}/${base}.pb.cc ${GEN_DIR}/${base}.pb.h ${GEN_DIR}/${base}.grpc.pb.cc ${GEN_DIR}/${base}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
            --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${rel}
    DEPENDS ${proto} protobuf::protoc
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "protoc ${rel}")
  list(APPEND PROTO_SRCS ${GEN_DIR}/${base}.pb.cc ${GEN_DIR}/${base}.grpc.pb.cc)
endforeach()
add_library(binpick_proto STATIC ${PROTO_SRCS})
target_include_directories(binpick_proto PUBLIC ${GEN_DIR})
target_link_libraries(binpick_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_compile_options(binpick_proto PRIVATE -w)

# The descriptor of grpc.health.v1 for the reflection pool (gRPC's built-in health service does not register it).
# An OBJECT library: linked into binpickd whole, so its static initializer registers the file although nothing
# calls it.
set(HEALTH_PROTO grpc/health/v1/health.proto)
set(HEALTH_OUTS ${GEN_DIR}/grpc/health/v1/health.pb.cc ${GEN_DIR}/grpc/health/v1/health.pb.h
                ${GEN_DIR}/grpc/health/v1/health.grpc.pb.cc ${GEN_DIR}/grpc/health/v1/health.grpc.pb.h)
add_custom_command(
  OUTPUT ${HEALTH_OUTS}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${GEN_DIR} --grpc_out=${GEN_DIR}
          --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${HEALTH_PROTO}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${HEALTH_PROTO} protobuf::protoc
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "protoc ${HEALTH_PROTO}")
add_library(binpick_health_proto OBJECT ${GEN_DIR}/grpc/health/v1/health.pb.cc
                                        ${GEN_DIR}/grpc/health/v1/health.grpc.pb.cc)
target_include_directories(binpick_health_proto PUBLIC ${GEN_DIR})
target_link_libraries(binpick_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_compile_options(binpick_health_proto PRIVATE -w)
