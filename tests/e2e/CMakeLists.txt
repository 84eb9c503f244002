# The standard gRPC reflection protocol, for the tests' own calls (health: binpick_health_proto, as binpickd).
set(E2E_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${E2E_GEN})
get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
set(E2E_PROTO_SRCS)
foreach(rel grpc/reflection/v1alpha/reflection.proto)
  string(REGEX REPLACE "\\.proto$" "" base ${rel})
  add_custom_command(
    OUTPUT ${E2E_GEN}/${base}.pb.cc ${E2E_GEN}/${base}.grpc.pb.cc ${E2E_GEN}/${base}.pb.h ${E2E_GEN}/${base}.grpc.pb.h
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/protos --cpp_out=${E2E_GEN}
            --grpc_out=${E2E_GEN} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN} ${rel}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/protos/${rel})
  list(APPEND E2E_PROTO_SRCS ${E2E_GEN}/${base}.pb.cc ${E2E_GEN}/${base}.grpc.pb.cc)
endforeach()

file(GLOB E2E_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(e2e_tests ${E2E_TEST_SOURCES} ${E2E_PROTO_SRCS} ${PROJECT_SOURCE_DIR}/clients/cpp/pick_commands.cc)
target_include_directories(e2e_tests PRIVATE ${E2E_GEN})
target_link_libraries(e2e_tests PRIVATE binpick_health_proto binpick_client binpick_server binpick_sim binpick_engine ${OpenCV_LIBS} CLI11::CLI11 SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(e2e_tests PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             BINPICKD_PATH="$<TARGET_FILE:binpickd>"
                                             BINPICK_CLI_PATH="$<TARGET_FILE:binpick>")
add_dependencies(e2e_tests binpickd binpick)
gtest_discover_tests(e2e_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-PostgresE2E.*" PROPERTIES TIMEOUT 120)
# PostgreSQL-backed binpickd (issue #18): the test starts its own PostgreSQL server.
target_link_libraries(e2e_tests PRIVATE binpick_test_postgres)
gtest_discover_tests(e2e_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "PostgresE2E.*" PROPERTIES TIMEOUT 120 LABELS postgres)

# Under the asan preset every test here is a "fast test" run with ASan/UBSan (ctest -L asan; tools/test.sh --asan).
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan)
endif()

# The HTTP console (issue #19): real binpickd, real HTTP, headless Chromium (Debian's chromium); label "web".
add_executable(web_e2e_tests web_console_e2e.cc ${PROJECT_SOURCE_DIR}/clients/cpp/pick_commands.cc)
target_link_libraries(web_e2e_tests PRIVATE binpick_client binpick_server binpick_sim binpick_engine ${OpenCV_LIBS}
                                            CLI11::CLI11 SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(web_e2e_tests PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                 BINPICKD_PATH="$<TARGET_FILE:binpickd>"
                                                 BINPICK_LOAD_PATH="$<TARGET_FILE:binpick-load>")
add_dependencies(web_e2e_tests binpickd binpick-load)
gtest_discover_tests(web_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 90 LABELS web)
