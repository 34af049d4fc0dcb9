# tvpd. daemon_core: the daemon's pure logic (health, the status line, latency statistics).
# daemon: its edges - threads, the poll loop over the serial lines, the recorder, stderr,
# signals and systemd's notification protocol.
tvp_add_library(daemon_core
  SOURCES health.cpp status.cpp latency.cpp
  PUBLIC_DEPS tvp::core tvp::link)

tvp_add_library(daemon
  SOURCES log.cpp notify.cpp part_writer.cpp recorder.cpp io_thread.cpp processing.cpp daemon.cpp
  PUBLIC_DEPS tvp::daemon_core tvp::runloop tvp::fc tvp::serial tvp::capture_open tvp::config tvp::recording
              Threads::Threads
  PRIVATE_DEPS PkgConfig::TOMLPLUSPLUS)
target_compile_definitions(tvp_daemon PRIVATE TVP_VERSION="${PROJECT_VERSION}")
if(LIBSYSTEMD_FOUND)
  target_link_libraries(tvp_daemon PRIVATE PkgConfig::LIBSYSTEMD)
  target_compile_definitions(tvp_daemon PRIVATE TVP_HAVE_LIBSYSTEMD=1)
else()
  message(STATUS "tvpd: libsystemd not found - built without sd_notify (READY/WATCHDOG/STATUS)")
  target_compile_definitions(tvp_daemon PRIVATE TVP_HAVE_LIBSYSTEMD=0)
endif()
