# End-to-end tests through the real CLIs: tvp-sim renders short flights into the build
# tree (kept between runs, re-rendered when the command or tvp-sim changes), tvp-replay
# runs them with --reference, the bars are checked on summary.json / fixes.csv.
if(TARGET tvp-sim AND TARGET tvp-replay)
  function(tvp_add_e2e_test name)
    tvp_add_test(${name} ${ARGN} LABELS e2e)
    target_compile_definitions(${name} PRIVATE
      TVP_SIM_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-sim>"
      TVP_REPLAY_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-replay>"
      TVP_E2E_DIR="${CMAKE_CURRENT_BINARY_DIR}/flights")
    add_dependencies(${name} tvp-sim tvp-replay)
  endfunction()
  tvp_add_e2e_test(test_replay_e2e
    SOURCES test_replay_e2e.cpp
    DEPS tvp::recording tvp::link tvp::config tvp_test_fc_oracles nlohmann_json::nlohmann_json)
  # Issue 10: smoothing with prediction, heading filter, fused height.
  tvp_add_e2e_test(test_smoothing_e2e
    SOURCES test_smoothing_e2e.cpp
    DEPS nlohmann_json::nlohmann_json)
endif()
