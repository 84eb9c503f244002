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


# Under the asan preset every test here is a "fast test" run with ASan/UBSan (ctest -L asan; tools/test.sh
# --asan-all), and the store's tests are also built alone, against binpick_store only (not the engine and gRPC
# behind binpick_server), as store_asan_tests: the part CI runs (ctest -L asan_ci; docs/testing.md, "Sanitizers").
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan)
  add_executable(store_asan_tests store_test.cc store_durability_test.cc store_retention_test.cc
                                  pick_outcome_store_test.cc sqlite_db_test.cc fault_vfs.cc)
  target_link_libraries(store_asan_tests PRIVATE binpick_test_postgres GTest::gtest_main)
  gtest_discover_tests(store_asan_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX asan_ci. TEST_FILTER "-*/Postgres"
                       PROPERTIES LABELS asan_ci)
  add_test(NAME asan_ci.StoreTestsOnPostgres COMMAND store_asan_tests --gtest_filter=*/Postgres)
  set_tests_properties(asan_ci.StoreTestsOnPostgres PROPERTIES TIMEOUT 180 LABELS "asan_ci;postgres")
endif()

# The server's units that need neither the engine nor the gRPC services (call limits, the call and pick recorders,
# metrics, health, transport credentials, the exception boundary, the derived cache), built from their own sources
# as server_asan_tests: in CI's ASan step too (ctest -L asan_ci; docs/testing.md, "Sanitizers").
if(BINPICK_ASAN)
  add_executable(server_asan_tests call_limits_test.cc call_recorder_test.cc derived_cache_test.cc
                                   exception_boundary_test.cc metrics_registry_test.cc pick_recorder_test.cc
                                   server_metrics_test.cc serving_health_test.cc transport_credentials_test.cc
                 ${PROJECT_SOURCE_DIR}/server/call_limits.cc ${PROJECT_SOURCE_DIR}/server/call_recorder.cc
                 ${PROJECT_SOURCE_DIR}/server/exception_boundary.cc ${PROJECT_SOURCE_DIR}/server/status_map.cc
                 ${PROJECT_SOURCE_DIR}/server/metrics_registry.cc ${PROJECT_SOURCE_DIR}/server/pick_recorder.cc
                 ${PROJECT_SOURCE_DIR}/server/server_metrics.cc ${PROJECT_SOURCE_DIR}/server/serving_health.cc
                 ${PROJECT_SOURCE_DIR}/server/transport_credentials.cc ${PROJECT_SOURCE_DIR}/server/auth_gate.cc
                 ${PROJECT_SOURCE_DIR}/server/auth.cc)
  target_link_libraries(server_asan_tests PRIVATE binpick_store binpick_proto binpick_health_proto gRPC::grpc++
                                                  spdlog::spdlog OpenSSL::Crypto Eigen3::Eigen GTest::gtest_main)
  gtest_discover_tests(server_asan_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX asan_ci. PROPERTIES LABELS asan_ci)
endif()
