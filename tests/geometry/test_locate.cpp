// Hand-derived cases for locate(): each expected value is worked out from the
// conventions (conventions.md) by hand, not by running the code.
#include <cmath>

#include <gtest/gtest.h>

#include "tvp/geometry/locate.hpp"

using namespace tvp::geometry;

namespace {
constexpr double kDeg = M_PI / 180.0;
const CameraModel kCam = CameraModel::from_fov(1920, 1080, 70.0 * kDeg);
const Eigen::Vector2d kCentre(959.5, 539.5);

Eigen::Vector3d uav_at(const Mount& mount, Attitude att, Eigen::Vector2d px, double h) {
  const auto loc = locate(kCam, mount, {px, att, h});
  EXPECT_TRUE(loc.has_value());
  return loc ? loc->uav_from_target_ned_m : Eigen::Vector3d::Constant(NAN);
}

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  EXPECT_LT((a - b).norm(), tol) << "got " << a.transpose() << ", expected " << b.transpose();
}
}  // namespace

TEST(Locate, Nadir) {
  expect_near(uav_at({}, {}, kCentre, 100.0), {0, 0, -100}, 1e-9);
}

TEST(Locate, PureRollRightWingDownLooksLeft) {
  // Roll φ turns body z towards −y (west at yaw 0): the target below the image centre
  // lies west of the UAV, so the UAV is east of the target by h·tan φ.
  const double h = 50.0, roll = 10.0 * kDeg;
  expect_near(uav_at({}, {roll, 0, 0}, kCentre, h), {0, h * std::tan(roll), -h}, 1e-9);
}

TEST(Locate, PurePitchNoseUpLooksForward) {
  // Pitch θ nose up turns body z towards +x (north at yaw 0).
  const double h = 80.0, pitch = 8.0 * kDeg;
  expect_near(uav_at({}, {0, pitch, 0}, kCentre, h), {-h * std::tan(pitch), 0, -h}, 1e-9);
}

TEST(Locate, ImageAxesMapToBodyAxes) {
  // Image right = body right, image up = body forward (default mount).
  const double h = 10.0, f = kCam.intrinsics().fx_px;
  expect_near(uav_at({}, {}, kCentre + Eigen::Vector2d(0.1 * f, 0), h), {0, -1.0, -h}, 1e-9);
  expect_near(uav_at({}, {}, kCentre + Eigen::Vector2d(0, -0.2 * f), h), {-2.0, 0, -h}, 1e-9);
}

TEST(Locate, Yaw90RotatesOffsets) {
  // Nose east: body right points south, so a target right of centre is south of the UAV.
  const double h = 20.0, f = kCam.intrinsics().fx_px;
  expect_near(uav_at({}, {0, 0, 90.0 * kDeg}, kCentre + Eigen::Vector2d(0.1 * f, 0), h), {2.0, 0, -h}, 1e-9);
}

TEST(Locate, LeverArm) {
  // Camera 0.5 m forward and 0.2 m below the centre of mass: at nadir the target is
  // straight below the camera; the camera is 0.2 m closer to the ground.
  Mount m;
  m.lever_arm_b_m = {0.5, 0.0, 0.2};
  expect_near(uav_at(m, {}, kCentre, 30.0), {-0.5, 0, -30.0}, 1e-9);
  expect_near(uav_at(m, {0, 0, 90.0 * kDeg}, kCentre, 30.0), {0, -0.5, -30.0}, 1e-9);
  const auto loc = locate(kCam, m, {kCentre, {}, 30.0});
  ASSERT_TRUE(loc);
  EXPECT_NEAR(loc->range_m, 29.8, 1e-9);
}

TEST(Locate, MisalignmentActsLikeAttitudeAtLevel) {
  Mount m;
  m.misalignment.roll_rad = 1.0 * kDeg;
  const double h = 220.0;
  expect_near(uav_at(m, {}, kCentre, h), {0, h * std::tan(1.0 * kDeg), -h}, 1e-9);
  // A 90° yaw misalignment turns image right into body backward: the target is behind.
  Mount y;
  y.misalignment.yaw_rad = 90.0 * kDeg;
  const double f = kCam.intrinsics().fx_px;
  expect_near(uav_at(y, {}, kCentre + Eigen::Vector2d(0.1 * f, 0), 10.0), {1.0, 0, -10.0}, 1e-9);
}

TEST(Locate, RejectsRaysAboveHorizonAndBadHeight) {
  EXPECT_FALSE(locate(kCam, {}, {kCentre, {0, 95.0 * kDeg, 0}, 100.0}));
  EXPECT_FALSE(locate(kCam, {}, {kCentre, {}, 0.0}));
  EXPECT_FALSE(locate(kCam, {}, {kCentre, {}, -5.0}));
  EXPECT_FALSE(locate(kCam, {}, {kCentre, {}, NAN}));
}

TEST(Locate, ProjectGroundPointInvertsLocate) {
  const Attitude att{3.0 * kDeg, -4.0 * kDeg, 123.0 * kDeg};
  Mount m;
  m.lever_arm_b_m = {0.1, -0.05, 0.3};
  const auto loc = locate(kCam, m, {{1400.25, 300.75}, att, 75.0});
  ASSERT_TRUE(loc);
  const auto px = project_ground_point(kCam, m, att, loc->uav_from_target_ned_m, Eigen::Vector3d::Zero());
  ASSERT_TRUE(px);
  EXPECT_LT((*px - Eigen::Vector2d(1400.25, 300.75)).norm(), 1e-9);
}

TEST(Locate, PaperFootprintFormulaErrorAt220mWith10DegPitch) {
  // The paper's eq. 7–10 counts tilt twice and takes the camera-frame depth as H. At
  // 220 m with 10° pitch, for a target seen at the image centre and at a quarter of the
  // frame off-centre, the footprint method's error against the exact intersection is
  // metres — larger than the whole error budget of §4.
  const double h = 220.0;
  const Attitude att{0.0, 10.0 * kDeg, 0.0};
  for (const Eigen::Vector2d& px : {kCentre, Eigen::Vector2d(1439.5, 269.5)}) {
    const auto exact = locate(kCam, {}, {px, att, h});
    ASSERT_TRUE(exact);
    const Eigen::Vector3d paper = paper_footprint_locate(kCam, {px, att, h});
    const double err_h = (paper - exact->uav_from_target_ned_m).head<2>().norm();
    RecordProperty(px == kCentre ? "paper_error_centre_m" : "paper_error_offcentre_m", std::to_string(err_h));
    std::printf("paper footprint formula at 220 m, pitch 10°, pixel (%.1f, %.1f): horizontal error %.2f m\n",
                px.x(), px.y(), err_h);
    EXPECT_GT(err_h, 0.5);
  }
  // At the centre the exact answer is h·tan(10°) = 38.79 m north offset; the paper's
  // formula gives H·sin(10°) = 38.20 m (depth H rotated by the pitch): 0.59 m short.
  // (The paper's image centre is (u0/2, v0/2) = (960, 540).)
  const Eigen::Vector3d paper_c = paper_footprint_locate(kCam, {{960.0, 540.0}, att, h});
  EXPECT_NEAR(paper_c.x(), -h * std::sin(10.0 * kDeg), 1e-9);
  EXPECT_NEAR(-h * std::tan(10.0 * kDeg) - paper_c.x(), -0.59, 0.01);
}

TEST(Heading, FromTargetAngleAtLevelAndTilted) {
  const double heading_t = 30.0 * kDeg;
  // At level, a UAV with yaw ψ sees the arrow (heading ψ_t) rotated by −(ψ − ψ_t) in
  // the image: arrow angle from image up = ψ_t − ψ.
  for (double yaw_deg : {0.0, 45.0, 170.0, -120.0}) {
    const double yaw = yaw_deg * kDeg;
    const double angle = wrap_pi(heading_t - yaw);
    EXPECT_NEAR(wrap_pi(heading_from_target(kCam, {}, {0, 0, 0.7}, kCentre, angle, heading_t) - yaw), 0.0, 1e-9);
  }
  // Tilted: render the arrow's direction exactly by projecting two ground points and
  // check the heading is recovered despite the perspective.
  const Attitude att{12.0 * kDeg, -9.0 * kDeg, 77.0 * kDeg};
  const Eigen::Vector3d uav(-6.0, 4.0, -25.0);
  const Eigen::Vector3d up_dir(std::cos(heading_t), std::sin(heading_t), 0.0);
  const auto p0 = project_ground_point(kCam, {}, att, uav, Eigen::Vector3d::Zero());
  const auto p1 = project_ground_point(kCam, {}, att, uav, 1e-3 * up_dir);
  ASSERT_TRUE(p0 && p1);
  const Eigen::Vector2d d = *p1 - *p0;
  const double angle = std::atan2(d.x(), -d.y());
  EXPECT_NEAR(wrap_pi(heading_from_target(kCam, {}, att, *p0, angle, heading_t) - att.yaw_rad), 0.0, 1e-5);
}

TEST(VisionHeight, RecoversHeightFromApparentSize) {
  const double size_m = 3.0;
  for (const auto& [att, uav] : {std::pair{Attitude{}, Eigen::Vector3d(0, 0, -40.0)},
                                 std::pair{Attitude{10.0 * kDeg, -7.0 * kDeg, 1.0}, Eigen::Vector3d(3, -2, -25.0)}}) {
    // Apparent area of a small square around the target centre by projecting its corners.
    const double s = 0.01;  // m, small so the local linearisation is exact to < 1e-6
    std::vector<Eigen::Vector2d> c;
    for (const auto& p : {Eigen::Vector3d(-s, -s, 0), Eigen::Vector3d(s, -s, 0), Eigen::Vector3d(s, s, 0),
                          Eigen::Vector3d(-s, s, 0)})
      c.push_back(*project_ground_point(kCam, {}, att, uav, p));
    double area = 0;
    for (int i = 0; i < 4; ++i) area += c[i].x() * c[(i + 1) % 4].y() - c[(i + 1) % 4].x() * c[i].y();
    const double side_px = std::sqrt(std::abs(area) / 2.0) * (size_m / (2 * s));
    const auto centre = project_ground_point(kCam, {}, att, uav, Eigen::Vector3d::Zero());
    const auto h = vision_height(kCam, {}, att, *centre, side_px, size_m);
    ASSERT_TRUE(h);
    EXPECT_NEAR(*h, -uav.z(), 1e-3 * -uav.z());
  }
}
