# libFuzzer targets, one per parser of untrusted input: tests/fuzz/<name>_fuzz.cc, seeds in corpus/<name>/.
# - Every build: <name>_replay = the entry point + replay_main.cc, run by ctest over its corpus (fuzz_replay.<name>),
#   so each target's short run also works under gcc in CI.
# - The fuzz preset (clang-14, BINPICK_FUZZ=ON): <name>_fuzz = the entry point under libFuzzer, for campaigns by hand:
#     cmake --preset fuzz && cmake --build --preset fuzz --target mesh_import_fuzz
#     build-fuzz/bin/mesh_import_fuzz -max_total_time=600 -rss_limit_mb=2048 -timeout=10 CORPUS tests/fuzz/corpus/mesh_import
#   There the parsers are compiled from their sources with -fsanitize=fuzzer-no-link (coverage), not the whole
#   engine, which keeps the instrumented build short.
option(BINPICK_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang)" OFF)

set(PARSER_SOURCES
  ${PROJECT_SOURCE_DIR}/engine/cloud/cloud_io.cc ${PROJECT_SOURCE_DIR}/engine/cloud/depth_image_cloud.cc
  ${PROJECT_SOURCE_DIR}/engine/cloud/packed_cloud.cc ${PROJECT_SOURCE_DIR}/engine/cloud/pcd_header.cc
  ${PROJECT_SOURCE_DIR}/engine/common/image_header.cc ${PROJECT_SOURCE_DIR}/engine/common/ply_header.cc
  ${PROJECT_SOURCE_DIR}/engine/common/real_number_syntax.cc
  ${PROJECT_SOURCE_DIR}/engine/mesh/ascii_stl_scan.cc ${PROJECT_SOURCE_DIR}/engine/mesh/declared_mesh_size.cc
  ${PROJECT_SOURCE_DIR}/engine/mesh/mesh_import.cc
  ${PROJECT_SOURCE_DIR}/engine/mesh/triangle_mesh.cc ${PROJECT_SOURCE_DIR}/engine/mesh/upload_only_io_system.cc
  ${PROJECT_SOURCE_DIR}/engine/recognition2d/gray_image_decode.cc)
# The cell drivers (binpick_cell would pull in the whole engine and client).
set(DRIVER_SOURCES
  ${PROJECT_SOURCE_DIR}/clients/cell/tcp_line_driver.cc ${PROJECT_SOURCE_DIR}/clients/cell/ur_script_driver.cc
  ${PROJECT_SOURCE_DIR}/clients/cell/rotation_conventions.cc ${PROJECT_SOURCE_DIR}/clients/cell/tcp_connection.cc
  ${PROJECT_SOURCE_DIR}/clients/cell/robot_driver.cc ${PROJECT_SOURCE_DIR}/clients/cell/move_check.cc
  ${PROJECT_SOURCE_DIR}/clients/cell/line_pose_reply.cc ${PROJECT_SOURCE_DIR}/clients/cell/bounded_resolve.cc)
# Built once for the three driver replays below and, under the asan preset, cell_asan_tests (tests/cell).
add_library(binpick_fuzz_drivers STATIC ${DRIVER_SOURCES})
target_include_directories(binpick_fuzz_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(binpick_fuzz_drivers PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings
                                                  absl::str_format)
# The CLI's JSON files (binpick_client would add its gRPC stubs; binpick_proto still links gRPC, see README).
set(JSON_SOURCES ${PROJECT_SOURCE_DIR}/clients/cpp/json_format.cc ${PROJECT_SOURCE_DIR}/clients/cpp/resource_files.cc)

if(BINPICK_FUZZ OR BINPICK_ASAN)
  # The parser sources of binpick_engine, built with binpick_engine's own settings and dependencies (whose imported
  # targets are defined per directory, hence found again here).
  find_package(PCL 1.13 REQUIRED COMPONENTS common io filters features kdtree search registration sample_consensus
               segmentation surface)
  find_package(embree 3 REQUIRED)
  add_library(binpick_fuzz_parsers STATIC ${PARSER_SOURCES})
  foreach(property INCLUDE_DIRECTORIES COMPILE_DEFINITIONS LINK_LIBRARIES INTERFACE_INCLUDE_DIRECTORIES
                   INTERFACE_LINK_LIBRARIES)
    get_target_property(value binpick_engine ${property})
    if(value)
      set_property(TARGET binpick_fuzz_parsers PROPERTY ${property} "${value}")
    endif()
  endforeach()
  set(ENGINE_PARSERS binpick_fuzz_parsers)
else()
  set(ENGINE_PARSERS binpick_engine)
endif()

# binpick_fuzz_target(<name> SOURCES <extra sources> LIBS <libraries>)
function(binpick_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(entry ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cc)
  add_executable(${name}_replay ${entry} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cc ${ARG_SOURCES})
  target_include_directories(${name}_replay PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name}_replay PRIVATE ${ARG_LIBS})
  add_test(NAME fuzz_replay.${name} COMMAND ${name}_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_replay.${name} PROPERTIES TIMEOUT 120)
  if(BINPICK_FUZZ)
    add_executable(${name}_fuzz ${entry} ${ARG_SOURCES})
    target_include_directories(${name}_fuzz PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name}_fuzz PRIVATE ${ARG_LIBS})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()

binpick_fuzz_target(packed_cloud LIBS ${ENGINE_PARSERS})
binpick_fuzz_target(depth_image LIBS ${ENGINE_PARSERS})
binpick_fuzz_target(gray_image LIBS ${ENGINE_PARSERS})
binpick_fuzz_target(cloud_file LIBS ${ENGINE_PARSERS})
binpick_fuzz_target(mesh_import LIBS ${ENGINE_PARSERS})
binpick_fuzz_target(json_spec SOURCES ${JSON_SOURCES} LIBS binpick_proto nlohmann_json::nlohmann_json absl::status
                    absl::statusor absl::strings)
binpick_fuzz_target(page_token LIBS binpick_store)
binpick_fuzz_target(line_frame LIBS binpick_fuzz_drivers)
binpick_fuzz_target(pose_reply LIBS binpick_fuzz_drivers)
binpick_fuzz_target(robot_reply LIBS Threads::Threads binpick_fuzz_drivers)

# Under the asan preset every replay here runs with ASan/UBSan in CI (ctest -L asan_ci; tools/test.sh), linked
# against the parser sources alone (binpick_fuzz_parsers above) rather than the whole engine.
if(BINPICK_ASAN)
  set_property(DIRECTORY PROPERTY LABELS asan asan_ci)
endif()
