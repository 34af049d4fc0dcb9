#pragma once
// Pinhole camera with OpenCV's distortion model (k1, k2, p1, p2, k3), conventions.md.
// Pixel (0, 0) is the centre of the top-left pixel; the camera frame is OpenCV's
// (x right, y down, z along the optical axis). Immutable after construction.

#include <string>

#include <Eigen/Core>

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

class CameraModel {
 public:
  /// Throws std::invalid_argument on non-positive size or focal length.
  explicit CameraModel(const Intrinsics& intrinsics);

  /// The paper's inputs (§3.3.2): resolution and field of view, no distortion.
  /// fx = (width / 2) / tan(FOVx / 2), cx = (width − 1) / 2 (conventions.md). When
  /// fov_y_rad <= 0 the pixels are taken as square (fy = fx).
  static CameraModel from_fov(int width_px, int height_px, double fov_x_rad, double fov_y_rad = 0.0);

  /// An OpenCV calibration file (cv::FileStorage YAML/XML as written by OpenCV's
  /// calibration sample: camera_matrix, distortion_coefficients, image_width, image_height).
  /// Throws std::runtime_error naming the file and the missing or malformed node.
  static CameraModel from_opencv_file(const std::string& path);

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
