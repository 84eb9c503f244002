file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(server_tests ${SERVER_TEST_SOURCES} fault_vfs.cc)
target_link_libraries(server_tests PRIVATE binpick_server GTest::gtest_main)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
# grpc.health.v1 client stubs for serving_health_test (issue #18).
target_link_libraries(server_tests PRIVATE binpick_health_proto)


# Under the asan preset every test here is a "fast test" run with ASan/UBSan (ctest -L asan; tools/test.sh --asan).
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan)
endif()
