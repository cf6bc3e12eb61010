add_executable(pwsim main.cpp netbench_cmd.cpp platform_cmd.cpp render_cmd.cpp tables_cmd.cpp variants_cmd.cpp diff_cmd.cpp output.cpp)
target_link_libraries(pwsim PRIVATE pwsim_model pwsim_algorithms CLI11::CLI11)
