#include "tvp/geometry/camera.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <opencv2/core.hpp>

namespace tvp::geometry {

CameraModel::CameraModel(const Intrinsics& intrinsics) : k_(intrinsics) {
  if (k_.width_px <= 0 || k_.height_px <= 0)
    throw std::invalid_argument("camera: image size must be positive, got " +
                                std::to_string(k_.width_px) + "x" + std::to_string(k_.height_px));
  if (!(k_.fx_px > 0.0) || !(k_.fy_px > 0.0) || !std::isfinite(k_.fx_px) || !std::isfinite(k_.fy_px))
    throw std::invalid_argument("camera: focal lengths fx, fy must be positive and finite");
  if (!std::isfinite(k_.cx_px) || !std::isfinite(k_.cy_px))
    throw std::invalid_argument("camera: principal point must be finite");
}

void validate(const CameraConfig& config) { check_params(config); }

CameraModel CameraModel::from_config(const CameraConfig& c, const std::string& calibration_path) {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  if (!c.calibration_file.empty()) return from_opencv_file(calibration_path);
  Intrinsics k = from_fov(c.width_px, c.height_px, c.fov_x_deg * kDegToRad, c.fov_y_deg * kDegToRad).intrinsics();
  k.distortion = c.distortion;
  return CameraModel(k);
}

CameraModel CameraModel::from_fov(int width_px, int height_px, double fov_x_rad, double fov_y_rad) {
  if (!(fov_x_rad > 0.0 && fov_x_rad < M_PI))
    throw std::invalid_argument("camera: horizontal field of view must be in (0, 180) degrees");
  if (fov_y_rad >= M_PI) throw std::invalid_argument("camera: vertical field of view must be below 180 degrees");
  Intrinsics k;
  k.width_px = width_px;
  k.height_px = height_px;
  k.fx_px = (width_px / 2.0) / std::tan(fov_x_rad / 2.0);
  k.fy_px = fov_y_rad > 0.0 ? (height_px / 2.0) / std::tan(fov_y_rad / 2.0) : k.fx_px;
  k.cx_px = (width_px - 1) / 2.0;
  k.cy_px = (height_px - 1) / 2.0;
  return CameraModel(k);
}

CameraModel CameraModel::from_opencv_file(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ))
      throw std::runtime_error(path + ": cannot open camera calibration file");
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": not a readable OpenCV calibration file (" + e.err + ")");
  }
  auto need = [&](const char* key) {
    cv::FileNode n = fs[key];
    if (n.empty()) throw std::runtime_error(path + ": calibration file has no '" + key + "' node");
    return n;
  };
  cv::Mat K, D;
  need("camera_matrix") >> K;
  need("distortion_coefficients") >> D;
  int w = 0, h = 0;
  need("image_width") >> w;
  need("image_height") >> h;
  if (K.rows != 3 || K.cols != 3)
    throw std::runtime_error(path + ": 'camera_matrix' must be 3x3");
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  const int n = static_cast<int>(D.total());
  const auto* d = D.ptr<double>();
  bool extra_zero = true;  // 8/12/14-coefficient files are accepted when the extra terms are zero
  for (int i = 5; i < n; ++i) extra_zero = extra_zero && d[i] == 0.0;
  if (n < 4 || (n > 5 && !extra_zero))
    throw std::runtime_error(path + ": 'distortion_coefficients' has " + std::to_string(n) +
                             " entries; tvp supports the 4/5-coefficient model (k1 k2 p1 p2 [k3])");
  Intrinsics k;
  k.width_px = w;
  k.height_px = h;
  k.fx_px = K.at<double>(0, 0);
  k.fy_px = K.at<double>(1, 1);
  k.cx_px = K.at<double>(0, 2);
  k.cy_px = K.at<double>(1, 2);
  k.distortion = {d[0], d[1], d[2], d[3], n >= 5 ? d[4] : 0.0};
  try {
    return CameraModel(k);
  } catch (const std::invalid_argument& bad) {
    throw std::runtime_error(path + ": " + bad.what());
  }
}

Eigen::Vector2d CameraModel::distort_normalised(const Eigen::Vector2d& xy) const noexcept {
  const Distortion& d = k_.distortion;
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  const double xd = x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y;
  return {k_.fx_px * xd + k_.cx_px, k_.fy_px * yd + k_.cy_px};
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p_cam) const noexcept {
  return distort_normalised({p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()});
}

Eigen::Vector2d CameraModel::undistort_normalised(const Eigen::Vector2d& uv_px) const noexcept {
  const Eigen::Vector2d target((uv_px.x() - k_.cx_px) / k_.fx_px, (uv_px.y() - k_.cy_px) / k_.fy_px);
  if (k_.distortion.is_zero()) return target;
  const Distortion& d = k_.distortion;
  // Newton iteration on the forward model (in normalised units). Starting from the
  // distorted point it converges quadratically for any lens whose distortion map is
  // monotonic over the field (which calibration of a usable lens guarantees).
  Eigen::Vector2d p = target;
  for (int it = 0; it < 30; ++it) {
    const double x = p.x(), y = p.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double dradial = d.k1 + r2 * (2.0 * d.k2 + 3.0 * d.k3 * r2);  // d radial / d r2
    const Eigen::Vector2d f(x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x) - target.x(),
                            y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y - target.y());
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
    J(0, 1) = 2.0 * x * y * dradial + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    J(1, 0) = 2.0 * x * y * dradial + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    J(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!(std::abs(det) > 1e-300)) break;
    const Eigen::Vector2d step((J(1, 1) * f.x() - J(0, 1) * f.y()) / det, (J(0, 0) * f.y() - J(1, 0) * f.x()) / det);
    p -= step;
    if (step.squaredNorm() < 1e-30) break;
  }
  return p;
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& uv_px) const noexcept {
  const Eigen::Vector2d xy = undistort_normalised(uv_px);
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

bool CameraModel::in_image(const Eigen::Vector2d& uv_px, double margin_px) const noexcept {
  return uv_px.x() >= -0.5 + margin_px && uv_px.y() >= -0.5 + margin_px &&
         uv_px.x() <= k_.width_px - 0.5 - margin_px && uv_px.y() <= k_.height_px - 0.5 - margin_px;
}

}  // namespace tvp::geometry
