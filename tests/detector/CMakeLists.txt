tvp_add_test(test_detector SOURCES test_detector.cpp DEPS tvp::detector opencv_imgproc opencv_imgcodecs tvp_test_common)
# The steps behind the façade (labelling, homography fit, the eq. 6 switch), through the
# detector's internal header.
tvp_add_test(test_detector_steps SOURCES test_detector_steps.cpp DEPS tvp::detector opencv_imgproc)
target_include_directories(test_detector_steps PRIVATE ${PROJECT_SOURCE_DIR}/src/detector)
tvp_add_test(test_detector_alloc SOURCES test_detector_alloc.cpp DEPS tvp::detector opencv_imgproc tvp_test_alloc_counter)
