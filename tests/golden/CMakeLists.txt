# Golden byte streams (tests/golden/README.md): the committed recordings replayed by the real
# tvp-replay must give the committed expected/ streams byte for byte. Re-bless after an
# intended change with tools/bless-golden.sh.
tvp_add_test(test_golden
  SOURCES test_golden.cpp
  DEPS tvp::recording tvp::config tvp_test_fc_oracles
  LABELS golden)
target_compile_definitions(test_golden PRIVATE
  TVP_REPLAY_EXE="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-replay>"
  TVP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  TVP_GOLDEN_OUT="${CMAKE_CURRENT_BINARY_DIR}/replays")
# Another architecture's libm/GeographicLib may round the last printed digit of a fix
# differently (README, "Tests under emulation"): there fixes.csv is compared within the
# cross-replay tolerances; nmea.txt and mavlink.bin stay byte for byte everywhere.
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(test_golden PRIVATE TVP_GOLDEN_FIXES_TOLERANT=1)
endif()
add_dependencies(test_golden tvp-replay)
