# End-to-end tests through the real CLIs: tvp-sim renders short flights into the build
# tree (kept between runs, re-rendered when the command or tvp-sim changes), tvp-replay
# runs them with --reference, the bars are checked on summary.json / fixes.csv.
if(TARGET tvp-sim AND TARGET tvp-replay)
  tvp_add_test(test_replay_e2e
    SOURCES test_replay_e2e.cpp
    DEPS tvp::recording tvp::link tvp::config tvp_test_fc_oracles nlohmann_json::nlohmann_json
    LABELS e2e)
  target_compile_definitions(test_replay_e2e PRIVATE
    TVP_SIM_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-sim>"
    TVP_REPLAY_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-replay>"
    TVP_E2E_DIR="${CMAKE_CURRENT_BINARY_DIR}/flights")
  add_dependencies(test_replay_e2e tvp-sim tvp-replay)
endif()
