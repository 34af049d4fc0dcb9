tvp_add_test(test_link_nmea SOURCES test_nmea.cpp DEPS tvp::link tvp_test_fc_oracles)
tvp_add_test(test_link_time_sync SOURCES test_time_sync.cpp DEPS tvp::link)
tvp_add_test(test_link_mavlink SOURCES test_mavlink.cpp DEPS tvp::link tvp_test_fc_oracles)
tvp_add_test(test_link_stream_requester SOURCES test_stream_requester.cpp DEPS tvp::link)
tvp_add_test(test_link_rate_gate SOURCES test_rate_gate.cpp DEPS tvp::link)

# Peer tests against independent implementations; exit 77 = skipped (peer not installed).
add_executable(test_link_gpsd_peer test_gpsd_peer.cpp)
target_link_libraries(test_link_gpsd_peer PRIVATE tvp::link tvp::serial nlohmann_json::nlohmann_json GTest::gtest)
tvp_target_warnings(test_link_gpsd_peer)
add_test(NAME link_gpsd_peer COMMAND test_link_gpsd_peer)
set_tests_properties(link_gpsd_peer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS peer)

add_executable(tvp_link_mavlink_peer mavlink_peer_main.cpp)
target_link_libraries(tvp_link_mavlink_peer PRIVATE tvp::link tvp::serial)
tvp_target_warnings(tvp_link_mavlink_peer)
# The venv that generated the MAVLink headers also has pymavlink + pyserial for this test.
add_dependencies(tvp_link_mavlink_peer tvp_mavlink_python)
add_test(NAME link_pymavlink_peer
  COMMAND ${TVP_MAVLINK_PYTHON_EXE} ${CMAKE_CURRENT_SOURCE_DIR}/pymavlink_peer.py $<TARGET_FILE:tvp_link_mavlink_peer>)
# "host": the host's python starts our peer program itself (no emulator in between), so
# the aarch64 test run (tools/ci-aarch64.sh) leaves it out.
set_tests_properties(link_pymavlink_peer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS "peer;host")

if(TVP_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# Our models of the flight controllers' parsers (PX4 GPSDriverNMEA, ArduPilot AP_GPS_NMEA and
# AP_GPS_MAV), used by the link, output, replay and golden tests.
add_library(tvp_test_fc_oracles STATIC fc_oracles.cpp mavlink_frames.cpp)
target_include_directories(tvp_test_fc_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tvp_test_fc_oracles PRIVATE tvp_mavlink_headers)
tvp_target_warnings(tvp_test_fc_oracles)
tvp_add_test(test_link_fc_oracles SOURCES test_fc_oracles.cpp DEPS tvp::link tvp_test_fc_oracles)
tvp_add_test(test_link_utc_time SOURCES test_utc_time.cpp DEPS tvp::link)
