add_executable(stereobs_cli stereobs.cpp config_command.cpp volume_command.cpp render_command.cpp run_command.cpp)
set_target_properties(stereobs_cli PROPERTIES OUTPUT_NAME stereobs)
target_link_libraries(stereobs_cli PRIVATE stereobs stereobs_warnings CLI11::CLI11)
target_compile_definitions(stereobs_cli PRIVATE STEREOBS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
