tvp_add_test(test_geometry
  SOURCES test_camera.cpp test_locate.cpp test_oracle.cpp test_geodesy.cpp test_uncertainty.cpp
  DEPS tvp::geometry ${OpenCV_LIBS} GeographicLib::GeographicLib)
