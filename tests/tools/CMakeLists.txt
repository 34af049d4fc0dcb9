tvp_add_test(test_budget SOURCES test_budget.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_budget PRIVATE TVP_BUDGET_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-budget>")
add_dependencies(test_budget tvp-budget)

# The tools never destroy or truncate a user's data: bad input, full disks, signals.
if(TARGET tvp-sim AND TARGET tvp-replay AND TARGET tvp-target)
  # Label host: it forks and execs the tools directly (signals need their pid), which
  # qemu-user cannot follow into an aarch64 binary.
  tvp_add_test(test_tools_data_safety SOURCES test_data_safety.cpp LABELS host)
  target_compile_definitions(test_tools_data_safety PRIVATE
    TVP_SIM_EXE="$<TARGET_FILE:tvp-sim>"
    TVP_REPLAY_EXE="$<TARGET_FILE:tvp-replay>"
    TVP_TARGET_EXE="$<TARGET_FILE:tvp-target>")
  add_dependencies(test_tools_data_safety tvp-sim tvp-replay tvp-target)
endif()
