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
                                                   benchmark::benchmark_main)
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

# Store read latency during a big mesh write (readers on their own connections), by hand.
add_executable(binpick-store-reads-during-write store_reads_during_write.cc)
target_link_libraries(binpick-store-reads-during-write PRIVATE binpick_store)
