# Robot-side cell client: rotation conventions, robot drivers (UR, TCP line, simulated), sensor sources, the loop.
add_library(binpick_cell STATIC
  rotation_conventions.cc robot_driver.cc tcp_connection.cc ur_script_driver.cc tcp_line_driver.cc
  simulated_robot.cc sensor_source.cc synthetic_bin_source.cc cell_loop.cc)
target_include_directories(binpick_cell PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(binpick_cell PUBLIC binpick_client binpick_sim binpick_engine ${OpenCV_LIBS} Eigen3::Eigen
                                          nlohmann_json::nlohmann_json absl::status absl::statusor absl::strings
                                          absl::str_format)

add_executable(binpick-cell binpick_cell_main.cc)
target_link_libraries(binpick-cell PRIVATE binpick_cell CLI11::CLI11)
