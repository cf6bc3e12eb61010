add_executable(fuzz_loaders fuzz_loaders.cpp)
target_link_options(fuzz_loaders PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_loaders PRIVATE pwsim_algorithms)
