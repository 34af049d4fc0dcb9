# Capture tests. The core and V4L2 tests need no OpenCV; OpenCV appears only as the oracle of
# the luma conversions and through the recording library in the file-backend test.
tvp_add_test(test_capture_core
  SOURCES test_params.cpp test_timestamp.cpp test_source.cpp test_v4l2_host.cpp
  DEPS tvp::capture tvp::capture_v4l2 tvp_test_alloc_counter)
target_include_directories(test_capture_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

tvp_add_test(test_capture_luma SOURCES test_luma.cpp DEPS tvp::capture opencv_core opencv_imgproc)

tvp_add_test(test_capture_file SOURCES test_file_source.cpp DEPS tvp::capture_file tvp::recording opencv_core)
target_include_directories(test_capture_file PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Instruction count per frame of the file backend (valgrind's header; not a test).
find_path(TVP_CALLGRIND_INCLUDE valgrind/callgrind.h)
if(TVP_CALLGRIND_INCLUDE)
  add_executable(callgrind_file_source callgrind_file_source.cpp)
  target_include_directories(callgrind_file_source SYSTEM PRIVATE ${TVP_CALLGRIND_INCLUDE})
  target_link_libraries(callgrind_file_source PRIVATE tvp::capture_file)
  tvp_target_warnings(callgrind_file_source)
endif()

if(TVP_BUILD_BENCHMARKS)
  add_executable(bench_capture bench_capture.cpp)
  target_include_directories(bench_capture PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(bench_capture PRIVATE tvp::capture benchmark::benchmark)
  tvp_target_warnings(bench_capture)
  add_test(NAME bench_capture_smoke COMMAND bench_capture --benchmark_min_time=0.01)
  set_tests_properties(bench_capture_smoke PROPERTIES LABELS "bench")
endif()

if(TARGET tvp::capture_libcamera)
  tvp_add_test(test_capture_libcamera SOURCES test_libcamera.cpp DEPS tvp::capture_libcamera)
  target_include_directories(test_capture_libcamera PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The V4L2 backend against the kernel's vivid driver, in a QEMU guest (label vm). Skips
# (exit 77) with a message when the vivid-vm tool is absent or QEMU cannot run.
# The tool lives next to the repository (../shared/tools/vivid-vm; one level further up for
# a git worktree under wt/); TVP_VIVID_VM_DIR points elsewhere.
set(TVP_VIVID_VM_DIR "" CACHE PATH "vivid-vm tool directory (default: ../shared/tools/vivid-vm beside the repository)")
set(vivid_vm_dir "${TVP_VIVID_VM_DIR}")
if(NOT vivid_vm_dir)
  set(vivid_vm_dir "${PROJECT_SOURCE_DIR}/../shared/tools/vivid-vm")
  if(NOT EXISTS "${vivid_vm_dir}" AND EXISTS "${PROJECT_SOURCE_DIR}/../../shared/tools/vivid-vm")
    set(vivid_vm_dir "${PROJECT_SOURCE_DIR}/../../shared/tools/vivid-vm")
  endif()
endif()
if(TARGET tvp::capture_v4l2)
  add_executable(vivid_test vm/vivid_test.cpp)
  target_link_libraries(vivid_test PRIVATE tvp::capture_v4l2)
  tvp_target_warnings(vivid_test)
  add_test(NAME capture.vivid_vm
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vm/run-vm-test.sh $<TARGET_FILE:vivid_test>
                   ${vivid_vm_dir} ${CMAKE_CURRENT_BINARY_DIR}/vivid-vm)
  set_tests_properties(capture.vivid_vm PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 600)
  # Per-frame cost in the guest under callgrind (vm/callgrind-in-vm.sh; a measurement).
  add_executable(vivid_bench vm/vivid_bench.cpp)
  target_link_libraries(vivid_bench PRIVATE tvp::capture_v4l2)
  tvp_target_warnings(vivid_bench)
endif()

tvp_add_test(test_tvp_capture_cli SOURCES test_tvp_capture_cli.cpp DEPS tvp::recording tvp::config opencv_core)
target_compile_definitions(test_tvp_capture_cli PRIVATE TVP_CAPTURE_CLI="${TVP_RUN_PREFIX}$<TARGET_FILE:tvp-capture>")
add_dependencies(test_tvp_capture_cli tvp-capture)
