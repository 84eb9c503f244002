# Robot-side cell client: rotation conventions, robot drivers (UR, TCP line, simulated), sensor sources, the
# configuration (cell_config, sensor_config, robot_config, config_fields) and the rig built from it, and the loop
# (cell_loop: the state machine; grasp_choice, pick_motion, proto_convert, gripper_kind_lookup: its steps;
# cell_report, simulated_world_report: its log lines and summary).
add_library(binpick_cell STATIC
  rotation_conventions.cc robot_driver.cc move_check.cc tcp_connection.cc bounded_resolve.cc ur_script_driver.cc tcp_line_driver.cc
  line_pose_reply.cc simulated_robot.cc sensor_source.cc synthetic_bin_source.cc cloud_folder_source.cc
  config_fields.cc sensor_config.cc robot_config.cc cell_config.cc cell_rig.cc
  cell_run_summary.cc proto_convert.cc grasp_choice.cc pick_motion.cc gripper_kind_lookup.cc cell_report.cc
  simulated_world_report.cc cell_loop.cc)
target_include_directories(binpick_cell PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(binpick_cell PUBLIC binpick_client binpick_sim binpick_engine ${OpenCV_LIBS} Eigen3::Eigen
                                          nlohmann_json::nlohmann_json absl::status absl::statusor absl::strings
                                          absl::str_format)

add_executable(binpick-cell binpick_cell_main.cc)
target_link_libraries(binpick-cell PRIVATE binpick_cell CLI11::CLI11)
