# Migrations are compiled into the binary, so binpickd always knows the schema it expects.
file(GLOB MIGRATION_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql)
set(MIGRATIONS_CC ${CMAKE_CURRENT_BINARY_DIR}/migrations_embedded.cc)
add_custom_command(
  OUTPUT ${MIGRATIONS_CC}
  COMMAND ${CMAKE_COMMAND} -DMIGRATIONS_DIR=${PROJECT_SOURCE_DIR}/migrations -DOUT=${MIGRATIONS_CC}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/store/embed_migrations.cmake
  DEPENDS ${MIGRATION_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/store/embed_migrations.cmake
  COMMENT "embedding migrations")

add_library(binpick_store STATIC store/sqlite_db.cc store/store.cc ${MIGRATIONS_CC})
target_include_directories(binpick_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(binpick_store PUBLIC absl::status absl::statusor absl::strings SQLite::SQLite3)
# PostgreSQL backend (issue #18 part 1): the SQL of the store written once for both databases (sql_store.cc).
find_package(PostgreSQL REQUIRED)
target_sources(binpick_store PRIVATE store/pg_db.cc store/postgres_store.cc store/sql_store.cc store/sqlite_store.cc)
target_link_libraries(binpick_store PUBLIC PostgreSQL::PostgreSQL)
# Token cache invalidation across replicas on PostgreSQL (LISTEN/NOTIFY, issue #18).
target_sources(binpick_store PRIVATE store/pg_token_listener.cc)

add_library(binpick_server STATIC admin_service.cc auth.cc calibration_solvers.cc derived_model_keys.cc exception_boundary.cc pick_convert.cc pick_model_cache.cc
                                  pick_service.cc planar_detector_cache.cc proto_convert.cc
                                  resource_repository.cc resource_services.cc resource_validation.cc sensor_to_world_mapping.cc status_map.cc)
target_link_libraries(binpick_server PUBLIC binpick_store binpick_engine binpick_proto gRPC::grpc++
                                            spdlog::spdlog OpenSSL::Crypto)

add_executable(binpickd binpickd_main.cc)
target_link_libraries(binpickd PRIVATE binpick_server binpick_health_proto gRPC::grpc++_reflection CLI11::CLI11)
# Transport, early authentication and per-cell call limits (issue #14 part 2 and 5).
target_sources(binpick_server PRIVATE auth_gate.cc call_limits.cc transport_credentials.cc)
# Health from a periodic store probe and drain (issue #18).
target_sources(binpick_server PRIVATE serving_health.cc)
# Metrics, the pick recorder and the read-only HTTP console (issue #19 parts 1-2; civetweb from Debian).
# Not find_package(civetweb): Debian's civetweb-config.cmake also imports /usr/bin/civetweb (package civetweb),
# which libcivetweb-dev does not install, and then fails.
find_path(CIVETWEB_INCLUDE_DIR civetweb.h REQUIRED)
find_library(CIVETWEB_LIBRARY NAMES civetweb REQUIRED)
target_sources(binpick_server PRIVATE metrics_registry.cc pick_recorder.cc server_metrics.cc web_console.cc
                                      web_console_assets.cc web_console_views.cc)
target_include_directories(binpick_server SYSTEM PRIVATE ${CIVETWEB_INCLUDE_DIR})
target_link_libraries(binpick_server PUBLIC ${CIVETWEB_LIBRARY} nlohmann_json::nlohmann_json)
# Catalog export/import for moving a database (issue #18: SQLite -> PostgreSQL).
target_sources(binpick_server PRIVATE catalog_transfer.cc)
# Recording of PlanPicks calls for replay (binpickd --record, issue #15 part 5).
target_sources(binpick_server PRIVATE call_recorder.cc)
