find_package(GTest REQUIRED)
include(GoogleTest)

# Engine unit tests: tests/engine/<module>/<name>_test.cc, one binary.
file(GLOB_RECURSE ENGINE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*_test.cc)
add_executable(engine_tests ${ENGINE_TEST_SOURCES})
target_link_libraries(engine_tests PRIVATE binpick_sim binpick_engine ${OpenCV_LIBS} nlohmann_json::nlohmann_json
                                           GTest::gtest_main)
target_compile_definitions(engine_tests PRIVATE BINPICK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60)
# Embree picks its instruction set at run time (engine/mesh/embree_scene.cc), so the engine tests run again with
# Embree forced to each instruction set below the machine's own: AVX2 where the CPU has AVX-512 (on a CPU without
# AVX-512 the default run already is the AVX2 run), and SSE4.2 everywhere.
file(READ /proc/cpuinfo BINPICK_CPUINFO LIMIT 20000)
if(BINPICK_CPUINFO MATCHES " avx2 " AND BINPICK_CPUINFO MATCHES " avx512f ")
  gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "embree_avx2."
                       PROPERTIES ENVIRONMENT "BINPICK_EMBREE_ISA=avx2")
endif()
# And a third time with SSE4.2, Embree's baseline (hit distances are ISA-independent since they are recomputed in
# double; this run keeps it so).
if(BINPICK_CPUINFO MATCHES " sse4_2 ")
  gtest_discover_tests(engine_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "embree_sse42."
                       PROPERTIES ENVIRONMENT "BINPICK_EMBREE_ISA=sse4.2")
endif()

add_subdirectory(server)
add_subdirectory(e2e)
add_subdirectory(bench)
add_subdirectory(cell)

# The Python client against a real binpickd (Debian's python3 with python3-grpcio).
add_test(NAME PythonClientE2E
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/client_e2e_test.py $<TARGET_FILE:binpickd>
                 $<TARGET_FILE:binpick-synth> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/python)
set_tests_properties(PythonClientE2E PROPERTIES TIMEOUT 120)

# The layering over the include graph (DESIGN.md): the engine reaches no server, client, proto, SQLite or gRPC
# header and its core not engine/sim/; the server reaches no engine/sim/; clients reach no server/.
add_test(NAME IncludesRespectTheLayering
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/include_layering_test.py ${PROJECT_SOURCE_DIR})
add_test(NAME IncludeLayeringCheckReportsPlantedViolationsWithFileAndLine
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering/include_layering_test.py --self-test)

# Every parser's fuzz target, replayed over its corpus (the libFuzzer campaigns: the fuzz preset, by hand).
add_subdirectory(fuzz)

# Issue #18: the deployment files checked without a cluster, and replicas on one database that fail over while
# one after the other is killed with SIGKILL (3 binpickd + HAProxy + 2 simulated cells; tools/ha_soak.py --short).
add_test(NAME DeploymentFilesAreConsistent
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_files_test.py $<TARGET_FILE:binpickd>
                 ${PROJECT_SOURCE_DIR})
add_test(NAME DeploymentFilesCheckFindsPlantedFaults
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_files_test.py $<TARGET_FILE:binpickd>
                 ${PROJECT_SOURCE_DIR} --self-test)
add_test(NAME HaFailoverE2E
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/ha_soak.py --short --bin-dir $<TARGET_FILE_DIR:binpickd>)
set_tests_properties(DeploymentFilesAreConsistent DeploymentFilesCheckFindsPlantedFaults PROPERTIES LABELS "ha")
set_tests_properties(HaFailoverE2E PROPERTIES LABELS "ha;e2e" TIMEOUT 300)
# The same short run on a throw-away PostgreSQL 15 that the script starts (initdb + pg_ctl in its run folder).
add_test(NAME HaFailoverPostgresE2E
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/ha_soak.py --short --postgres
                 --bin-dir $<TARGET_FILE_DIR:binpickd>)
set_tests_properties(HaFailoverPostgresE2E PROPERTIES LABELS "ha;e2e;postgres" TIMEOUT 300)

# The documentation: every relative link and anchor resolves (pages other branches still write may dangle), and
# README's quick start is what .ci/run and tools/demo.sh run (tools/check_docs.py).
add_test(NAME DocsLinksResolve
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_docs.py links ${PROJECT_SOURCE_DIR})
add_test(NAME ReadmeQuickStartIsWhatCiAndDemoRun
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_docs.py quickstart ${PROJECT_SOURCE_DIR})
add_test(NAME DocsCheckReportsPlantedBrokenLinksAndCommands
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_docs.py --self-test)
set_tests_properties(DocsLinksResolve ReadmeQuickStartIsWhatCiAndDemoRun DocsCheckReportsPlantedBrokenLinksAndCommands
                     PROPERTIES LABELS docs TIMEOUT 30)

# Under AddressSanitizer + UBSan (the asan preset; labelled in their directories; docs/testing.md, "Sanitizers"):
# - asan_tests, ctest -L asan_ci: what CI runs (tools/test.sh): server_asan_tests and cell_asan_tests (the server
#   and cell units built without the engine; tests/server, tests/cell), every fuzz corpus replay (the parsers of
#   untrusted input, the cell drivers' reply parsers, page tokens, JSON specs) and the store's tests on SQLite and
#   PostgreSQL.
# - asan_all_tests, ctest -L asan: every test of tests/server, tests/cell, tests/e2e and tests/fuzz, by hand
#   (tools/test.sh --asan-all): the engine, gRPC and the end-to-end runs too long for CI's 45 minutes on 2 cores.
if(BINPICK_ASAN)
  set(FUZZ_REPLAYS packed_cloud_replay depth_image_replay gray_image_replay cloud_file_replay mesh_import_replay
      json_spec_replay page_token_replay line_frame_replay pose_reply_replay robot_reply_replay)
  add_custom_target(asan_tests DEPENDS store_asan_tests server_asan_tests cell_asan_tests ${FUZZ_REPLAYS})
  add_custom_target(asan_all_tests DEPENDS asan_tests server_tests cell_tests e2e_tests)
endif()

# clang-format-14 --dry-run --Werror on the files that already pass (tools/clang_format_files.txt; the whole lint,
# clang-tidy included, is the `lint` target, by hand).
find_program(CLANG_FORMAT_14 clang-format-14)
if(CLANG_FORMAT_14)
  add_test(NAME LintFormatListedFilesPass COMMAND bash ${PROJECT_SOURCE_DIR}/tools/lint.sh ${PROJECT_BINARY_DIR} --format-only)
  set_tests_properties(LintFormatListedFilesPass PROPERTIES LABELS lint TIMEOUT 60)
endif()

# The Docker image's runtime stage installs RUNTIME_PKGS only: they must carry every library binpickd and binpick
# load (the image built without libpcl-segmentation1.13 could not start binpickd; docs/operations.md, Docker).
add_test(NAME RuntimePackagesCoverBinpickdLibraries
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docker/runtime_packages_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:binpickd> $<TARGET_FILE:binpick>)
set_tests_properties(RuntimePackagesCoverBinpickdLibraries PROPERTIES LABELS docker TIMEOUT 120)

# tools/demo.sh --tls in a throw-away copy of the tree on the built binaries: a CA made at run time, binpickd with
# mutual TLS, the demo's picks and a short binpick-cell run over it, plaintext and certificate-less clients refused.
add_test(NAME DemoOverTlsE2E
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/demo/demo_tls_test.py ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE_DIR:binpickd>)
set_tests_properties(DemoOverTlsE2E PROPERTIES LABELS "demo;tls;e2e" TIMEOUT 300)
