# test_security (made by tests/CMakeLists.txt from the *.cpp here) attacks `rigmpc emulate` over
# loopback as a separate process, with the loopback helpers of tests/io: build the binary first.
target_include_directories(test_security PRIVATE ${PROJECT_SOURCE_DIR}/tests/io)
add_dependencies(test_security rigmpc)
