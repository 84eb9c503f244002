# Cell client tests: rotation conventions, the UR and TCP-line drivers against fake robots on loopback, and the
# cell loop end to end against the real binpickd.
file(GLOB CELL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_executable(cell_tests ${CELL_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/clients/cpp/pick_commands.cc)
target_link_libraries(cell_tests PRIVATE binpick_cell binpick_client binpick_engine ${OpenCV_LIBS} CLI11::CLI11
                                         SQLite::SQLite3 GTest::gtest_main)
target_compile_definitions(cell_tests PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              BINPICKD_PATH="$<TARGET_FILE:binpickd>"
                                              BINPICK_CELL_PATH="$<TARGET_FILE:binpick-cell>"
                                              BINPICK_CLI_PATH="$<TARGET_FILE:binpick>")
add_dependencies(cell_tests binpickd binpick-cell binpick)
gtest_discover_tests(cell_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 180)

# Under the asan preset every test here is a "fast test" run with ASan/UBSan (ctest -L asan; tools/test.sh --asan).
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan)
endif()

# The robot drivers against fake robots on loopback (UR script, TCP line, the link's reconnects, bounded name
# resolution, rotation conventions), built from the drivers' own sources as cell_asan_tests: in CI's ASan step too
# (ctest -L asan_ci; docs/testing.md, "Sanitizers").
if(BINPICK_ASAN)
  add_executable(cell_asan_tests ur_script_driver_test.cc tcp_line_driver_test.cc robot_link_test.cc
                                 bounded_resolve_test.cc rotation_conventions_test.cc)
  # The drivers' 8 sources, built once for the driver replays too (tests/fuzz).
  target_link_libraries(cell_asan_tests PRIVATE binpick_fuzz_drivers GTest::gtest_main)
  gtest_discover_tests(cell_asan_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX asan_ci. PROPERTIES LABELS asan_ci)
endif()
