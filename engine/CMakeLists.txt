# The stateless vision engine: no gRPC, no protobuf, no SQLite.
# Each subfolder holds one algorithm per .h/.cc pair; all of them but sim/ make up binpick_engine.
# PCL and Embree are private: their headers are included only in .cc files (PCL compiles slowly).
find_package(PCL 1.13 REQUIRED COMPONENTS common io filters features kdtree search registration sample_consensus segmentation surface)
find_package(embree 3 REQUIRED)

file(GLOB BINPICK_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc)
list(FILTER BINPICK_ENGINE_SOURCES EXCLUDE REGEX "/engine/sim/[^/]*\\.cc$")
add_library(binpick_engine STATIC ${BINPICK_ENGINE_SOURCES})
target_include_directories(binpick_engine PUBLIC ${PROJECT_SOURCE_DIR} ${OpenCV_INCLUDE_DIRS})
target_include_directories(binpick_engine SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(binpick_engine PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(binpick_engine
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings ${OpenCV_LIBS}
  PRIVATE assimp::assimp ${PCL_LIBRARIES} embree)

# Simulation apart from the core: the synthetic bin (drop, settle, depth render, visibility, depth PNG files) and
# the synthetic conveyor belt, for tests, benchmarks, binpick-synth and the cell's simulated sources. The engine
# core and the server never use it (tests/layering/include_layering_test.py checks the includes).
file(GLOB BINPICK_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cc)
add_library(binpick_sim STATIC ${BINPICK_SIM_SOURCES})
target_link_libraries(binpick_sim PUBLIC binpick_engine PRIVATE nlohmann_json::nlohmann_json)
