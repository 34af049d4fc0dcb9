#pragma once
// Pinhole camera with OpenCV's distortion model (k1, k2, p1, p2, k3), docs/conventions.md.
// Pixel (0, 0) is the centre of the top-left pixel; the camera frame is OpenCV's
// (x right, y down, z along the optical axis). Immutable after construction.

#include <string>

#include <Eigen/Core>

#include "tvp/core/params.hpp"

namespace tvp::geometry {

struct Distortion {
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
  bool is_zero() const noexcept { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
};

struct Intrinsics {
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0, fy_px = 0.0;
  double cx_px = 0.0, cy_px = 0.0;
  Distortion distortion;
};

struct CameraConfig;

/// [camera] as configured: either an OpenCV calibration file, or resolution + field of
/// view + distortion (the paper's FOVx/FOVy/u0/v0).
struct CameraConfig {
  std::string calibration_file;  ///< "" = the keys below; relative to the configuration file
  int width_px = 1920;
  int height_px = 1080;
  double fov_x_deg = 70.0;
  double fov_y_deg = 0.0;  ///< 0 = square pixels
  Distortion distortion;   ///< with the fov keys; a calibration file brings its own

  // Not keys: filled in when the section is read (the configuration's folder is needed).
  std::string resolved_calibration_path;  ///< calibration_file relative to that folder
  Intrinsics intrinsics;                  ///< from_config(*this, resolved_calibration_path)
};

/// The [camera] keys and their allowed values.
template <class V>
void visit_params(V& v, CameraConfig& c) {
  v.text("calibration_file", c.calibration_file);
  v.integer("width_px", c.width_px, IntRange{1, 100000});
  v.integer("height_px", c.height_px, IntRange{1, 100000});
  v.number("fov_x_deg", c.fov_x_deg, Range{0.0, 180.0, true, true});
  v.number("fov_y_deg", c.fov_y_deg, Range{0.0, 180.0, false, true});
  v.number("k1", c.distortion.k1, any_number());
  v.number("k2", c.distortion.k2, any_number());
  v.number("p1", c.distortion.p1, any_number());
  v.number("p2", c.distortion.p2, any_number());
  v.number("k3", c.distortion.k3, any_number());
}

/// Throws tvp::ParamError naming the [camera] key.
void validate(const CameraConfig& config);

class CameraModel {
 public:
  /// Throws std::invalid_argument on non-positive size or focal length.
  explicit CameraModel(const Intrinsics& intrinsics);

  /// The paper's inputs (§3.3.2): resolution and field of view, no distortion.
  /// fx = (width / 2) / tan(FOVx / 2), cx = (width − 1) / 2 (docs/conventions.md). When
  /// fov_y_rad <= 0 the pixels are taken as square (fy = fx).
  static CameraModel from_fov(int width_px, int height_px, double fov_x_rad, double fov_y_rad = 0.0);

  /// An OpenCV calibration file (cv::FileStorage YAML/XML as written by OpenCV's
  /// calibration sample: camera_matrix, distortion_coefficients, image_width, image_height).
  /// Throws std::runtime_error naming the file and the missing or malformed node.
  static CameraModel from_opencv_file(const std::string& path);

  /// The camera a [camera] section describes: from_opencv_file(calibration_path) when it
  /// names a calibration file (calibration_path = calibration_file resolved by the caller),
  /// else from_fov with its distortion. Degrees are converted here, once.
  static CameraModel from_config(const CameraConfig& config, const std::string& calibration_path);

  const Intrinsics& intrinsics() const noexcept { return k_; }
  int width_px() const noexcept { return k_.width_px; }
  int height_px() const noexcept { return k_.height_px; }

  /// Camera-frame point (z > 0) to distorted pixel coordinates.
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const noexcept;

  /// Normalised undistorted image coordinates (x/z, y/z) to distorted pixels.
  Eigen::Vector2d distort_normalised(const Eigen::Vector2d& xy) const noexcept;

  /// Pixel to undistorted normalised coordinates (x/z, y/z): the inverse of the
  /// distortion by Gauss–Newton; converges to < 1e-12 within the calibrated field.
  Eigen::Vector2d undistort_normalised(const Eigen::Vector2d& uv_px) const noexcept;

  /// Pixel to unit ray in the camera frame.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv_px) const noexcept;

  /// Whether a pixel lies inside the image (with an optional margin in pixels).
  bool in_image(const Eigen::Vector2d& uv_px, double margin_px = 0.0) const noexcept;

 private:
  Intrinsics k_;
};

}  // namespace tvp::geometry
