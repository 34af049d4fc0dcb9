tvp_add_test(test_budget SOURCES test_budget.cpp DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_budget PRIVATE TVP_BUDGET_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-budget>")
add_dependencies(test_budget tvp-budget)
