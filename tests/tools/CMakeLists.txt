# The command-line programs of tools/, each run as a user would run it: test_<program>_cli
# (options, outputs, errors), test_<program>_e2e (whole flights through the CLIs) and
# test_tools_* (what all of them promise).
tvp_add_test(test_tvp_budget_cli SOURCES test_tvp_budget_cli.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_tvp_budget_cli PRIVATE TVP_BUDGET_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-budget>")
add_dependencies(test_tvp_budget_cli tvp-budget)

tvp_add_test(test_tvp_sim_cli SOURCES test_tvp_sim_cli.cpp DEPS tvp::recording tvp::config opencv_core)
target_compile_definitions(test_tvp_sim_cli PRIVATE TVP_SIM_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-sim>")
add_dependencies(test_tvp_sim_cli tvp-sim)

tvp_add_test(test_tvp_target_cli SOURCES test_tvp_target_cli.cpp DEPS tvp::target opencv_imgcodecs)
target_compile_definitions(test_tvp_target_cli PRIVATE TVP_TARGET_CLI="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-target>")
add_dependencies(test_tvp_target_cli tvp-target)

# End-to-end flights through the real CLIs: tvp-sim renders short flights into the build
# tree (kept between runs, re-rendered when the command or tvp-sim changes), tvp-replay
# runs them with --reference, the bars are checked on summary.json / fixes.csv.
tvp_add_test(test_tvp_replay_e2e
  SOURCES test_tvp_replay_e2e.cpp
  DEPS tvp::recording tvp::link tvp::config tvp_test_fc_oracles nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_tvp_replay_e2e PRIVATE
  TVP_SIM_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-sim>"
  TVP_REPLAY_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-replay>"
  TVP_E2E_DIR="${CMAKE_CURRENT_BINARY_DIR}/flights")
add_dependencies(test_tvp_replay_e2e tvp-sim tvp-replay)

# Issue 10: smoothing with prediction, heading filter, fused height (same helpers, e2e_cli.hpp).
tvp_add_test(test_tvp_replay_smoothing_e2e
  SOURCES test_tvp_replay_smoothing_e2e.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS e2e)
target_compile_definitions(test_tvp_replay_smoothing_e2e PRIVATE
  TVP_SIM_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-sim>"
  TVP_REPLAY_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-replay>"
  TVP_E2E_DIR="${CMAKE_CURRENT_BINARY_DIR}/flights")
add_dependencies(test_tvp_replay_smoothing_e2e tvp-sim tvp-replay)

# The tools never destroy or truncate a user's data: bad input, full disks, signals.
# Label host: it forks and execs the tools directly (signals need their pid), which
# qemu-user cannot follow into an aarch64 binary.
tvp_add_test(test_tools_data_safety SOURCES test_data_safety.cpp LABELS host)
target_compile_definitions(test_tools_data_safety PRIVATE
  TVP_SIM_EXE="$<TARGET_FILE:tvp-sim>"
  TVP_REPLAY_EXE="$<TARGET_FILE:tvp-replay>"
  TVP_TARGET_EXE="$<TARGET_FILE:tvp-target>")
add_dependencies(test_tools_data_safety tvp-sim tvp-replay tvp-target)

# tvpd end to end: the real tvpd with the FC simulator (pymavlink from the build venv),
# gpsd and socat on ptys; real time (about 10 s each).
tvp_add_test(test_tvpd_e2e
  SOURCES test_tvpd_e2e.cpp
  DEPS tvp::recording tvp::geometry tvp_test_fc_oracles nlohmann_json::nlohmann_json
  LABELS e2e)
target_include_directories(test_tvpd_e2e PRIVATE ${PROJECT_SOURCE_DIR}/tests/link)
target_compile_definitions(test_tvpd_e2e PRIVATE
  TVP_TVPD_EXE="$<TARGET_FILE:tvpd>" TVP_SIM_EXE="$<TARGET_FILE:tvp-sim>" TVP_REPLAY_EXE="$<TARGET_FILE:tvp-replay>"
  TVP_PYTHON_EXE="${TVP_MAVLINK_PYTHON_EXE}" TVP_FC_SIM_PY="${PROJECT_SOURCE_DIR}/tools/tvp-fc-sim/tvp-fc-sim.py")
add_dependencies(test_tvpd_e2e tvpd tvp-sim tvp-replay tvp_mavlink_python)
