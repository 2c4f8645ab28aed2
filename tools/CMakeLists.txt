# Procedures that are not tests: run by hand, each prints what it found.
rigmpc_all_libraries(libs)
add_executable(rigmpc_calibrate_emulator calibrate_emulator.cpp)
target_include_directories(rigmpc_calibrate_emulator PRIVATE ${PROJECT_SOURCE_DIR}/tests/identify)
target_compile_definitions(rigmpc_calibrate_emulator PRIVATE RIGMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(rigmpc_calibrate_emulator PRIVATE ${libs} Threads::Threads)
