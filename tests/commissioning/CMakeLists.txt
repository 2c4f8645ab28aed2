# test_commissioning (made by tests/CMakeLists.txt from the *.cpp here) runs `rigmpc check`,
# `identify`, `run` and `emulate` as processes, and tests app/plant_yaml.cpp: build the binary first.
target_sources(test_commissioning PRIVATE ${PROJECT_SOURCE_DIR}/app/plant_yaml.cpp)
target_include_directories(test_commissioning PRIVATE ${PROJECT_SOURCE_DIR}/app)
add_dependencies(test_commissioning rigmpc)
