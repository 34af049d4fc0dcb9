tvp_add_executable(tvp-budget SOURCES main.cpp DEPS tvp::geometry CLI11::CLI11 nlohmann_json::nlohmann_json)
