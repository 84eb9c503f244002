add_library(binpick_client STATIC admin_commands.cc binpick_client.cc json_format.cc resource_files.cc)
target_include_directories(binpick_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(binpick_client PUBLIC binpick_proto gRPC::grpc++ absl::status absl::statusor absl::strings
                                            nlohmann_json::nlohmann_json CLI11::CLI11 OpenSSL::Crypto)

add_executable(binpick binpick_main.cc pick_commands.cc calibrate_commands.cc teach_command.cc)
target_link_libraries(binpick PRIVATE binpick_client binpick_engine CLI11::CLI11)
# binpick replay: recorded PlanPicks sent again and compared (issue #15 part 5).
target_sources(binpick_client PRIVATE replay_command.cc replay_diff.cc)
