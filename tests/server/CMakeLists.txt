# A throw-away PostgreSQL server for tests (initdb + pg_ctl), shared by the store, e2e and replica tests.
add_library(binpick_test_postgres STATIC postgres_fixture.cc)
target_link_libraries(binpick_test_postgres PUBLIC binpick_store)

file(GLOB SERVER_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(server_tests ${SERVER_TEST_SOURCES} fault_vfs.cc)
target_link_libraries(server_tests PRIVATE binpick_server binpick_test_postgres GTest::gtest_main)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-*/Postgres")
# The store tests' PostgreSQL variants in one process: they share the server it starts (initdb + pg_ctl).
add_test(NAME StoreTestsOnPostgres COMMAND server_tests --gtest_filter=*/Postgres)
set_tests_properties(StoreTestsOnPostgres PROPERTIES TIMEOUT 120 LABELS postgres)
# grpc.health.v1 client stubs for serving_health_test (issue #18).
target_link_libraries(server_tests PRIVATE binpick_health_proto)


# Under the asan preset every test here is a "fast test" run with ASan/UBSan (ctest -L asan; tools/test.sh --asan).
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan)
endif()
