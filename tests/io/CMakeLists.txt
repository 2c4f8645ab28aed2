# test_io (made by tests/CMakeLists.txt from the *.cpp here) also tests app/plant_factory.cpp, and
# runs `rigmpc emulate` as a separate process: build the binary first.
target_sources(test_io PRIVATE ${PROJECT_SOURCE_DIR}/app/plant_factory.cpp)
target_include_directories(test_io PRIVATE ${PROJECT_SOURCE_DIR}/app)
add_dependencies(test_io rigmpc)
