// Independent oracle: cv::projectPoints projects a known ground point for a random pose;
// locate() must recover the UAV position from that pixel. OpenCV's projection shares no
// code with ours (its own rotation, distortion and pinhole implementation).
#include <cmath>
#include <random>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "tvp/geometry/locate.hpp"

using namespace tvp::geometry;

TEST(LocateOracle, RecoversPoseProjectedByOpenCv) {
  constexpr double kDeg = M_PI / 180.0;
  Intrinsics k;
  k.width_px = 1920;
  k.height_px = 1080;
  k.fx_px = 1380.2;
  k.fy_px = 1377.9;
  k.cx_px = 962.1;
  k.cy_px = 536.4;
  k.distortion = {-0.09, 0.021, 3e-4, -2e-4, -0.002};
  const CameraModel cam(k);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << k.distortion.k1, k.distortion.k2, k.distortion.p1,
                     k.distortion.p2, k.distortion.k3);

  std::mt19937_64 rng(20221118);
  std::uniform_real_distribution<double> tilt(-30.0 * kDeg, 30.0 * kDeg), yaw(-M_PI, M_PI),
      log_h(std::log(0.3), std::log(400.0)), lever(-0.3, 0.3), mis(-1.0 * kDeg, 1.0 * kDeg), u01(0.05, 0.95);
  int checked = 0;
  double worst_m = 0, worst_px = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Attitude att{tilt(rng), tilt(rng), yaw(rng)};
    Mount mount;
    mount.misalignment = {mis(rng), mis(rng), mis(rng)};
    mount.lever_arm_b_m = {lever(rng), lever(rng), 0.5 * lever(rng)};
    const double h = std::exp(log_h(rng));
    const Eigen::Matrix3d R_nb = body_to_ned(att);
    const Eigen::Matrix3d R_nc = R_nb * mount.camera_to_body();
    const Eigen::Vector3d uav(0.0, 0.0, -h);
    const Eigen::Vector3d cam_pos = uav + R_nb * mount.lever_arm_b_m;
    if (cam_pos.z() >= 0.0) continue;
    // A ground point somewhere in the view (chosen through our own unproject only to
    // land in the image; the check below uses OpenCV's projection of it).
    const Eigen::Vector3d ray = R_nc * cam.unproject({u01(rng) * 1919.0, u01(rng) * 1079.0});
    if (ray.z() < 0.1) continue;
    const Eigen::Vector3d ground = cam_pos + (-cam_pos.z() / ray.z()) * ray;

    // OpenCV pose: world (target NED) → camera.
    const Eigen::Matrix3d R_cw = R_nc.transpose();
    const Eigen::Vector3d t_cw = -R_cw * cam_pos;
    cv::Mat R_cv, rvec, tvec;
    cv::eigen2cv(R_cw, R_cv);
    cv::Rodrigues(R_cv, rvec);
    tvec = (cv::Mat_<double>(3, 1) << t_cw.x(), t_cw.y(), t_cw.z());
    std::vector<cv::Point3d> obj{{ground.x(), ground.y(), ground.z()}};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, rvec, tvec, K, D, img);
    const Eigen::Vector2d px(img[0].x, img[0].y);

    const auto loc = locate(cam, mount, {px, att, h}, 0.0);
    ASSERT_TRUE(loc) << "trial " << trial;
    const Eigen::Vector3d expected = uav - ground;
    worst_m = std::max(worst_m, (loc->uav_from_target_ned_m - expected).norm());
    const auto back = project_ground_point(cam, mount, att, uav - ground, Eigen::Vector3d::Zero());
    ASSERT_TRUE(back);
    worst_px = std::max(worst_px, (*back - px).norm());
    ++checked;
  }
  EXPECT_GE(checked, 300);
  EXPECT_LT(worst_m, 1e-6);
  EXPECT_LT(worst_px, 1e-6);
  std::printf("oracle: %d poses, worst position error %.3g m, worst reprojection %.3g px\n", checked, worst_m,
              worst_px);
}
