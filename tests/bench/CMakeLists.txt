find_package(benchmark REQUIRED)
# Each *_bench.cc is a Google Benchmark binary; each eval_*.cc a timed evaluation CLI (binpick-eval-<name>).
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
list(FILTER BENCH_SOURCES EXCLUDE REGEX "pick_roundtrip_bench")  # built below: it needs the client and server
foreach(src ${BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_definitions(${name} PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE binpick_sim binpick_engine ${OpenCV_LIBS} benchmark::benchmark_main)
endforeach()
file(GLOB EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/eval_*.cc)
foreach(src ${EVAL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REPLACE "eval_" "binpick-eval-" exe ${name})
  string(REPLACE "_" "-" exe ${exe})
  add_executable(${exe} ${src})
  target_compile_definitions(${exe} PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${exe} PRIVATE binpick_sim binpick_engine ${OpenCV_LIBS})
endforeach()

# PlanPicks round trip through a real binpickd (started by the benchmark itself) vs the engine in-process.
add_executable(pick_roundtrip_bench pick_roundtrip_bench.cc ${PROJECT_SOURCE_DIR}/clients/cpp/pick_commands.cc)
target_link_libraries(pick_roundtrip_bench PRIVATE binpick_client binpick_sim binpick_engine ${OpenCV_LIBS} CLI11::CLI11
                                                   benchmark::benchmark)
target_compile_definitions(pick_roundtrip_bench PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                        BINPICKD_PATH="$<TARGET_FILE:binpickd>")
add_dependencies(pick_roundtrip_bench binpickd)

# The grasp safety check (issue 5) verifies the engine's grasps with FCL mesh-against-mesh; FCL is never in the engine.
find_package(fcl REQUIRED)
target_link_libraries(binpick-eval-grasp PRIVATE fcl)

# The 3D evaluation runs OpenCV's PPF detector (contrib surface_matching) side by side when it is installed.
find_library(OPENCV_SURFACE_MATCHING_LIB opencv_surface_matching)
if(OPENCV_SURFACE_MATCHING_LIB)
  target_link_libraries(binpick-eval-3d PRIVATE ${OPENCV_SURFACE_MATCHING_LIB})
  target_compile_definitions(binpick-eval-3d PRIVATE BINPICK_HAVE_OPENCV_PPF)
endif()

# The strict 3D yardstick end to end, short: 2 seeded bins of 8 elbows, random and settled, through PlanPicks
# (exit code 1 when a scene or a pick fails). The full evaluation is by hand: binpick-eval-3d (README).
add_test(NAME Eval3dStrictYardstickShort COMMAND binpick-eval-3d 2 8 elbow)
set_tests_properties(Eval3dStrictYardstickShort PROPERTIES TIMEOUT 120)
find_package(ZLIB REQUIRED)
# binpick-load: simulated cells (2D, 3D picks, catalog reads) and a bomber against a real binpickd (issue #14).
add_executable(binpick-load load_generator.cc ${PROJECT_SOURCE_DIR}/clients/cpp/pick_commands.cc)
target_link_libraries(binpick-load PRIVATE binpick_client binpick_server binpick_sim binpick_engine ${OpenCV_LIBS}
                                           CLI11::CLI11 GTest::gtest ZLIB::ZLIB)
target_compile_definitions(binpick-load PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                BINPICKD_PATH="$<TARGET_FILE:binpickd>")
add_dependencies(binpick-load binpickd)
# --db postgresql starts a throw-away PostgreSQL with the tests' fixture (tests/server/postgres_fixture).
target_link_libraries(binpick-load PRIVATE binpick_test_postgres)
# The short version for ctest (the 10-minute run is by hand, README: Hardening). binpickd's message limit at 16 MiB
# and the bombs sized from it (18 MiB oversize, 12 MiB unauthenticated): making and sending 300 + 200 MiB bombs
# was half of the run's 60-80 s on a loaded machine.
add_test(NAME LoadGeneratorShort COMMAND binpick-load --cells 4 --duration-s 4 --warmup-s 1 --rss-every-s 0 --compare
                                         --max-message-mib 16)
set_tests_properties(LoadGeneratorShort PROPERTIES TIMEOUT 120)
# The throughput table's short version (issue #18): both backends (PostgreSQL started by the run), 1 and 2 replicas.
add_test(NAME LoadThroughputTableShort COMMAND binpick-load --db sqlite,postgresql --replicas 1,2 --only 2d --cells 2
                                                            --duration-s 2 --warmup-s 1)
set_tests_properties(LoadThroughputTableShort PROPERTIES TIMEOUT 120 LABELS postgres)
# Store read latency during a big mesh write (readers on their own connections), by hand.
add_executable(binpick-store-reads-during-write store_reads_during_write.cc)
target_link_libraries(binpick-store-reads-during-write PRIVATE binpick_store)
# Store latency on SQLite and PostgreSQL side by side (issue #18), by hand.
add_executable(binpick-store-backend-latency store_backend_latency.cc)
target_link_libraries(binpick-store-backend-latency PRIVATE binpick_test_postgres)
# The strict 3D yardstick (strict_3d_scoring.cc) is shared by the 3D evaluation and the teach evaluation (issue 21).
target_sources(binpick-eval-3d PRIVATE strict_3d_scoring.cc)
target_sources(binpick-eval-teach PRIVATE strict_3d_scoring.cc)
# binpick-belt-drain: binpick-cell's synthetic belt drained in-process through the 2D pick (issue 17's soak finding).
add_executable(binpick-belt-drain belt_drain.cc)
target_link_libraries(binpick-belt-drain PRIVATE binpick_cell binpick_sim binpick_engine ${OpenCV_LIBS})
target_compile_definitions(binpick-belt-drain PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The scan-speed evaluation (issue 16) settles its piles as the strict 3D yardstick does.
target_sources(binpick-eval-scan-speed PRIVATE strict_3d_scoring.cc)
