# tvp_target_warnings(<target>): the project's warning set on one target.
function(tvp_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(TVP_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# tvp_add_library(<name> SOURCES ... [DEPS ...]): a stage library tvp_<name>
# exported as tvp::<name>, public headers in include/.
function(tvp_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(tvp_${name} STATIC ${ARG_SOURCES})
  add_library(tvp::${name} ALIAS tvp_${name})
  target_include_directories(tvp_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(tvp_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  set_target_properties(tvp_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  tvp_target_warnings(tvp_${name})
endfunction()

# tvp_add_executable(<name> SOURCES ... [DEPS ...]): a program installed to bin/.
function(tvp_add_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  tvp_target_warnings(${name})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()
