#pragma once
// The libcamera backend (Debian 12: libcamera 0.0.3): a camera by id or by index in the
// camera manager's list, one stream (R8 = grey, NV12, NV16, YUV420, YUYV or UYVY), its buffers
// allocated once and each request reused (Request::reuse) for the life of the stream. Fixed
// exposure and gain are libcamera controls (AeEnable, ExposureTime, AnalogueGain), the frame
// rate is FrameDurationLimits; per frame, SensorTimestamp and ExposureTime come from the
// request's metadata (timestamp.hpp). libcamera's own log goes to our Logger's category
// "capture.libcamera" at warning level and above.
//
// Threads: libcamera completes requests on its own thread; they are handed to dequeue()
// through a queue. release() re-queues a request and may be called from any thread
// (Camera::queueRequest is thread-safe). libcamera allows one CameraManager per process: one
// libcamera source at a time, and list_cameras() only while none is open.

#include <memory>
#include <string>
#include <vector>

#include "tvp/capture/device.hpp"

namespace tvp::capture::libcamera {

std::unique_ptr<Device> make_device(const CaptureParams& params, const Logger& log);
/// The threaded source. Throws CaptureError (no camera, camera not found, format not offered).
std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log);

struct CameraReport {
  std::string id;
  std::string model;     ///< properties::Model, "" if the camera does not say
  std::string location;  ///< "front", "back", "external", ""
  /// "NV12 320x240–1920x1080", … for the viewfinder role.
  std::vector<std::string> formats;
  /// Controls the camera accepts, "ExposureTime [min..max]".
  std::vector<std::string> controls;
};

/// Starts a camera manager and lists its cameras (empty: none found). Throws CaptureError
/// when the camera manager cannot start or another one is running in this process.
std::vector<CameraReport> list_cameras(const Logger& log);

/// libcamera's version string ("v0.0.3").
std::string version();

}  // namespace tvp::capture::libcamera
