# The commands, as a module the pwsim program loads for every command line
# but `--version` (cli/launcher.cpp): the module links SimGrid, whose
# loading costs about 50 ms that printing the version should not pay.
add_library(pwsim_cli MODULE main.cpp netbench_cmd.cpp platform_cmd.cpp render_cmd.cpp tables_cmd.cpp variants_cmd.cpp
                             diff_cmd.cpp output.cpp frame_child.cpp frame_runner.cpp
                             setting_options.cpp settings_cmd.cpp shear_warp_cmd.cpp)
target_link_libraries(pwsim_cli PRIVATE pwsim_model pwsim_algorithms CLI11::CLI11)
set_target_properties(pwsim_cli PROPERTIES PREFIX "lib")
# The static libraries' symbols stay inside the module: calls among them
# are direct, and loading it resolves only what it takes from elsewhere.
target_link_options(pwsim_cli PRIVATE "LINKER:--exclude-libs,ALL")

add_executable(pwsim launcher.cpp)
target_include_directories(pwsim PRIVATE ${PROJECT_BINARY_DIR}/algorithms/generated)
target_compile_definitions(pwsim PRIVATE PWSIM_CLI_MODULE_PATH="$<TARGET_FILE:pwsim_cli>")
target_link_libraries(pwsim PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(pwsim pwsim_cli)
