# bench_recording: bytes/s, recorder cost, replay speed and accuracy of each recording
# mode (issue 13; src/recording/README.md, "Measured"). Not registered with CTest.
add_executable(bench_recording eval_recording.cpp)
# bench/town.hpp (issue 14's procedural town) adds the `town` subcommand.
target_include_directories(bench_recording PRIVATE ${PROJECT_SOURCE_DIR}/bench)
target_link_libraries(bench_recording PRIVATE tvp::pipeline tvp::recording tvp::config CLI11::CLI11 opencv_core)
tvp_target_warnings(bench_recording)
