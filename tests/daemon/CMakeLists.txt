tvp_add_test(test_daemon_core SOURCES test_daemon_core.cpp DEPS tvp::daemon)

# The real tvpd, with the FC simulator (pymavlink from the build venv), gpsd and socat on
# ptys; real time (about 10 s each).
tvp_add_test(test_tvpd_e2e
  SOURCES test_tvpd_e2e.cpp
  DEPS tvp::recording tvp::geometry tvp_test_fc_oracles nlohmann_json::nlohmann_json
  LABELS "daemon;e2e")
target_include_directories(test_tvpd_e2e PRIVATE ${PROJECT_SOURCE_DIR}/tests/link)
target_compile_definitions(test_tvpd_e2e PRIVATE
  TVP_TVPD_EXE="$<TARGET_FILE:tvpd>" TVP_SIM_EXE="$<TARGET_FILE:tvp-sim>" TVP_REPLAY_EXE="$<TARGET_FILE:tvp-replay>"
  TVP_PYTHON_EXE="${TVP_MAVLINK_PYTHON_EXE}" TVP_FC_SIM_PY="${PROJECT_SOURCE_DIR}/tools/tvp-fc-sim/tvp-fc-sim.py")
add_dependencies(test_tvpd_e2e tvpd tvp-sim tvp-replay tvp_mavlink_python)
