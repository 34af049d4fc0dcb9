tvp_add_library(recording
  SOURCES csv.cpp files.cpp frames.cpp libav.cpp regions.cpp params.cpp recording.cpp output_files.cpp
  PUBLIC_DEPS tvp::core tvp::geometry Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::LIBAV PkgConfig::ZSTD Threads::Threads)
