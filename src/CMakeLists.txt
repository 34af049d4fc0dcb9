# One folder per pipeline stage; pure logic first, hardware edges last.
set(TVP_STAGES
  core        # value types shared by every stage (Fix, telemetry samples)
  geometry    # pixel → camera → body → NED → WGS84, uncertainty
  target      # the cooperative target: one definition → print files, renderer, templates
  detector    # binarise → segment → normalised correlation; search modes
  sim         # synthetic flight renderer with exact truth (used by tools and tests)
  recording   # recording directories and CSV files (docs/conventions.md)
  capture     # frame sources: the pure interface, then its backends (V4L2, libcamera, file)
  link        # MAVLink 2 and NMEA 0183 encoders/parsers (pure)
  output      # per-fix FC output streams (NMEA epochs, MAVLink frames) at their rates
  pipeline    # telemetry buffer, per-frame fix, smoothing
  config      # TOML configuration: maps each section onto its stage's parameters
  runloop     # the one run loop of tvpd and tvp-replay: telemetry coverage wait → pipeline
  fc          # the FC session: MAVLink reader, time sync, UTC, stream requests, outputs (pure)
  serial      # termios serial port, one line as a poll-driven state machine (hardware edge)
  daemon      # tvpd's threads: capture → run loop → FC session → serial, recorder, systemd (edges)
)
foreach(stage IN LISTS TVP_STAGES)
  add_subdirectory(${stage})
endforeach()
