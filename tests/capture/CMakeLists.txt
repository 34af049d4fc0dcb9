# Capture tests. The core and V4L2 tests need no OpenCV; OpenCV appears only as the oracle of
# the luma conversions and through the recording library in the file-backend test.
tvp_add_test(test_capture_core
  SOURCES test_params.cpp test_timestamp.cpp test_source.cpp test_v4l2_host.cpp
  DEPS tvp::capture tvp::capture_v4l2 tvp_test_alloc_counter)
target_include_directories(test_capture_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

tvp_add_test(test_capture_luma SOURCES test_luma.cpp DEPS tvp::capture opencv_core opencv_imgproc)

if(TARGET tvp::capture_file)
  tvp_add_test(test_capture_file SOURCES test_file_source.cpp DEPS tvp::capture_file tvp::recording opencv_core)
endif()

if(TARGET tvp::capture_libcamera)
  tvp_add_test(test_capture_libcamera SOURCES test_libcamera.cpp DEPS tvp::capture_libcamera)
endif()
