# What every command-line tool shares at its edge (signals); not part of the pipeline.
add_library(tvp_tool_common STATIC interrupt.cpp)
target_include_directories(tvp_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
tvp_target_warnings(tvp_tool_common)
