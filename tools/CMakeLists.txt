add_executable(binpick-synth binpick_synth_main.cc)
target_link_libraries(binpick-synth PRIVATE binpick_sim binpick_engine ${OpenCV_LIBS} CLI11::CLI11 nlohmann_json::nlohmann_json)
