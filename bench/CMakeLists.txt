# Measurement programs (not tests: CTest runs none of them). Each folder is self-contained.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/recording/CMakeLists.txt)
  add_subdirectory(recording)
endif()
