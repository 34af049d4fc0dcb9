tvp_add_test(link_nmea_test SOURCES test_nmea.cpp DEPS tvp::link)
tvp_add_test(link_time_sync_test SOURCES test_time_sync.cpp DEPS tvp::link)
tvp_add_test(link_mavlink_test SOURCES test_mavlink.cpp DEPS tvp::link)

# Peer tests against independent implementations; exit 77 = skipped (peer not installed).
add_executable(link_gpsd_peer_test test_gpsd_peer.cpp)
target_link_libraries(link_gpsd_peer_test PRIVATE tvp::link tvp::serial nlohmann_json::nlohmann_json GTest::gtest)
tvp_target_warnings(link_gpsd_peer_test)
add_test(NAME link_gpsd_peer COMMAND link_gpsd_peer_test)
set_tests_properties(link_gpsd_peer PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS peer)
