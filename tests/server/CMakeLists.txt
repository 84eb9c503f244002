file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(server_tests ${SERVER_TEST_SOURCES} fault_vfs.cc)
target_link_libraries(server_tests PRIVATE binpick_server GTest::gtest_main)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60)
