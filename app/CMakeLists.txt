# Each subcommand lives in its own cmd_*.cpp and registers itself (app/command.hpp).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
rigmpc_all_libraries(libs)
add_executable(rigmpc ${sources})
target_include_directories(rigmpc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rigmpc PRIVATE ${libs} Threads::Threads)
target_link_libraries(rigmpc PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(rigmpc PRIVATE Boost::iostreams Boost::filesystem)
target_compile_definitions(rigmpc PRIVATE RIGMPC_VERSION="${PROJECT_VERSION}"
  RIGMPC_INSTALL_DATADIR="${CMAKE_INSTALL_FULL_DATADIR}/rigmpc"
  RIGMPC_BUILD_APP_DIR="${CMAKE_CURRENT_BINARY_DIR}" RIGMPC_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
