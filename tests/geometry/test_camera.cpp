#include <cmath>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tvp/geometry/camera.hpp"

using tvp::geometry::CameraModel;
using tvp::geometry::Intrinsics;

namespace {
constexpr double kDeg = M_PI / 180.0;

Intrinsics distorted_1080p() {
  Intrinsics k;
  k.width_px = 1920;
  k.height_px = 1080;
  k.fx_px = 1371.0;
  k.fy_px = 1369.0;
  k.cx_px = 955.3;
  k.cy_px = 541.7;
  k.distortion = {-0.12, 0.03, 2e-4, -3e-4, -0.004};
  return k;
}
}  // namespace

TEST(Camera, FromFovFollowsConventions) {
  const auto cam = CameraModel::from_fov(1920, 1080, 70.0 * kDeg);
  const auto& k = cam.intrinsics();
  EXPECT_NEAR(k.fx_px, 960.0 / std::tan(35.0 * kDeg), 1e-9);
  EXPECT_DOUBLE_EQ(k.fy_px, k.fx_px);
  EXPECT_DOUBLE_EQ(k.cx_px, 959.5);
  EXPECT_DOUBLE_EQ(k.cy_px, 539.5);
  // The image's left and right edges (pixel −0.5 and 1919.5) are ±35° off axis.
  const Eigen::Vector3d right = cam.unproject({1919.5, 539.5});
  EXPECT_NEAR(std::atan2(right.x(), right.z()), 35.0 * kDeg, 1e-12);
  const auto cam2 = CameraModel::from_fov(1920, 1080, 70.0 * kDeg, 42.0 * kDeg);
  EXPECT_NEAR(cam2.intrinsics().fy_px, 540.0 / std::tan(21.0 * kDeg), 1e-9);
}

TEST(Camera, RejectsNonsense) {
  EXPECT_THROW(CameraModel::from_fov(0, 1080, 1.0), std::invalid_argument);
  EXPECT_THROW(CameraModel::from_fov(1920, 1080, 0.0), std::invalid_argument);
  EXPECT_THROW(CameraModel::from_fov(1920, 1080, M_PI), std::invalid_argument);
}

TEST(Camera, UndistortInvertsDistortOverTheImage) {
  const CameraModel cam(distorted_1080p());
  double worst_px = 0.0;
  for (int v = 0; v < 1080; v += 37) {
    for (int u = 0; u < 1920; u += 41) {
      const Eigen::Vector2d uv(u + 0.25, v + 0.75);
      const Eigen::Vector2d xy = cam.undistort_normalised(uv);
      worst_px = std::max(worst_px, (cam.distort_normalised(xy) - uv).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-9);
}

TEST(Camera, ProjectMatchesUnproject) {
  const CameraModel cam(distorted_1080p());
  const Eigen::Vector3d p(3.0, -2.0, 10.0);
  const Eigen::Vector2d uv = cam.project(p);
  const Eigen::Vector3d ray = cam.unproject(uv);
  EXPECT_LT((ray - p.normalized()).norm(), 1e-12);
}

TEST(Camera, LoadsOpenCvCalibrationFile) {
  const auto path = (std::filesystem::temp_directory_path() / "tvp_test_calib.yaml").string();
  const Intrinsics k = distorted_1080p();
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << k.width_px << "image_height" << k.height_px;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
    fs << "distortion_coefficients"
       << (cv::Mat_<double>(5, 1) << k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2,
           k.distortion.k3);
  }
  const auto cam = CameraModel::from_opencv_file(path);
  EXPECT_EQ(cam.width_px(), 1920);
  EXPECT_DOUBLE_EQ(cam.intrinsics().fy_px, k.fy_px);
  EXPECT_DOUBLE_EQ(cam.intrinsics().cy_px, k.cy_px);
  EXPECT_DOUBLE_EQ(cam.intrinsics().distortion.p2, k.distortion.p2);
  EXPECT_DOUBLE_EQ(cam.intrinsics().distortion.k3, k.distortion.k3);
  std::filesystem::remove(path);
}

TEST(Camera, CalibrationFileErrorsNameFileAndNode) {
  const auto path = (std::filesystem::temp_directory_path() / "tvp_test_calib_bad.yaml").string();
  {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    fs << "camera_matrix" << cv::Mat::eye(3, 3, CV_64F);
  }
  try {
    CameraModel::from_opencv_file(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("distortion_coefficients"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(CameraModel::from_opencv_file("/nonexistent/calib.yaml"), std::runtime_error);
}
