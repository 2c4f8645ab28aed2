# rigmpc_library(NAME DEPS <targets...>)
# A library from NAME/src/*.cpp with public headers in NAME/include/rigmpc/NAME/.
# Sources are globbed so that adding a file needs no CMake edit.
function(rigmpc_library name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  if(NOT sources)
    return()  # a folder joins the build once it holds code
  endif()
  add_library(rigmpc_${name} STATIC ${sources})
  add_library(rigmpc::${name} ALIAS rigmpc_${name})
  target_include_directories(rigmpc_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(rigmpc_${name} PUBLIC ${ARG_DEPS})
  set_property(GLOBAL APPEND PROPERTY RIGMPC_LIBRARIES rigmpc_${name})
endfunction()

# The libraries that exist in this build, for the executables that use them all.
function(rigmpc_all_libraries out)
  get_property(libs GLOBAL PROPERTY RIGMPC_LIBRARIES)
  set(${out} ${libs} PARENT_SCOPE)
endfunction()
