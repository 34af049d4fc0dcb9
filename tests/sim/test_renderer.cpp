// The renderer's geometry and sensor model, checked against independent computations:
// the forward projection of tvp::geometry (CameraModel::project via project_ground_point)
// rather than the renderer's own backward ray casting.

#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tvp/geometry/locate.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/target/target.hpp"

namespace tvp::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

geometry::CameraModel distorted_camera(int w, int h) {
  geometry::Intrinsics k = geometry::CameraModel::from_fov(w, h, 70.0 * kDeg).intrinsics();
  k.cx_px += 3.7;  // an off-centre principal point, as calibrations give
  k.cy_px -= 2.1;
  k.distortion = {-0.21, 0.06, 0.0012, -0.0009, -0.004};
  return geometry::CameraModel(k);
}

geometry::Mount tilted_mount() {
  geometry::Mount m;
  m.misalignment = {0.8 * kDeg, -0.5 * kDeg, 1.3 * kDeg};
  m.lever_arm_b_m = {0.12, -0.05, 0.09};
  return m;
}

// A black scene with one white disk at the origin.
Scene disk_scene(double radius_m) {
  Scene s;
  s.ground.contrast = 0.0;
  s.ground.mean_albedo = 0.0;
  s.target.kind = TargetPlacement::Kind::disk;
  s.target.disk_radius_m = radius_m;
  s.target.white_albedo = 1.0;
  return s;
}

RenderOptions exact_options() {
  RenderOptions o;
  o.read_noise_dn = 0.0;
  o.shot_noise_dn = 0.0;
  o.vignetting = 0.0;
  return o;
}

// Centroid of the projected disk's area: the boundary projected forwards (4096 points)
// and the polygon centroid by the shoelace formula. Returns also the polygon area.
Eigen::Vector2d projected_disk_centroid(const geometry::CameraModel& cam, const geometry::Mount& mount,
                                        const Pose& pose, double radius_m, double* area_px2 = nullptr) {
  constexpr int kN = 4096;
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < kN; ++i) {
    const double a = 2.0 * M_PI * i / kN;
    const auto q = geometry::project_ground_point(cam, mount, pose.attitude, pose.uav_from_target_ned_m,
                                                  {radius_m * std::cos(a), radius_m * std::sin(a), 0.0});
    EXPECT_TRUE(q.has_value());
    pts.push_back(*q);
  }
  double A2 = 0.0, cx = 0.0, cy = 0.0;
  for (int i = 0; i < kN; ++i) {
    const Eigen::Vector2d& p = pts[i];
    const Eigen::Vector2d& q = pts[(i + 1) % kN];
    const double c = p.x() * q.y() - q.x() * p.y();
    A2 += c;
    cx += (p.x() + q.x()) * c;
    cy += (p.y() + q.y()) * c;
  }
  if (area_px2) *area_px2 = std::abs(A2) / 2.0;
  return {cx / (3.0 * A2), cy / (3.0 * A2)};
}

Eigen::Vector2d image_centroid(const cv::Mat& linear, double* mass = nullptr) {
  double m = 0.0, mu = 0.0, mv = 0.0;
  for (int v = 0; v < linear.rows; ++v)
    for (int u = 0; u < linear.cols; ++u) {
      const double w = linear.at<float>(v, u);
      m += w, mu += w * u, mv += w * v;
    }
  if (mass) *mass = m;
  return {mu / m, mv / m};
}

struct DiskCase {
  double radius_m;
  Pose pose;
};

TEST(Renderer, DiskCentroidMatchesAnalyticProjectionAtTiltedPosesWithDistortion) {
  const auto cam = distorted_camera(320, 240);
  const auto mount = tilted_mount();
  // Heights and offsets chosen so the disk lands at different places, including near the
  // image corners where the distortion is strongest; radii give ~10 px and ~30 px disks.
  std::vector<DiskCase> cases;
  const auto pose = [](double n, double e, double h, double r, double p, double y) {
    Pose q;
    q.uav_from_target_ned_m = {n, e, -h};
    q.attitude = {r * kDeg, p * kDeg, y * kDeg};
    return q;
  };
  cases.push_back({0.25, pose(0.3, -0.2, 12.0, 9.0, -14.0, 37.0)});
  cases.push_back({0.25, pose(-2.1, 3.9, 11.0, -12.0, 8.0, -121.0)});
  cases.push_back({0.25, pose(3.8, 2.5, 9.0, 4.0, 16.0, 175.0)});
  cases.push_back({0.6, pose(1.5, -4.0, 10.0, 15.0, 5.0, 63.0)});
  cases.push_back({0.6, pose(-0.7, 0.4, 8.5, -6.0, -11.0, -20.0)});
  for (const DiskCase& c : cases) {
    Renderer r(cam, mount, disk_scene(c.radius_m), exact_options());
    cv::Mat out;
    r.render({c.pose, 1.0, Eigen::Vector2d::Zero(), 0}, out);
    double area = 0.0, mass = 0.0;
    const Eigen::Vector2d expected = projected_disk_centroid(cam, mount, c.pose, c.radius_m, &area);
    const Eigen::Vector2d got = image_centroid(r.linear(), &mass);
    std::printf("disk at (%.1f, %.1f) diameter %.1f px: error %.4f px, centre projection differs by %.4f px\n", expected.x(), expected.y(), 2.0 * std::sqrt(area / M_PI), (got - expected).norm(), (*geometry::project_ground_point(cam, mount, c.pose.attitude, c.pose.uav_from_target_ned_m, Eigen::Vector3d::Zero()) - expected).norm());
    EXPECT_TRUE(cam.in_image(expected, std::sqrt(area / M_PI) + 2.0)) << "disk must be fully in view";
    EXPECT_LT((got - expected).norm(), 0.05) << "at " << expected.transpose() << " got " << got.transpose()
                                             << " diameter " << 2.0 * std::sqrt(area / M_PI) << " px";
    // The coverage integral is the area: the antialiasing is faithful, not just symmetric.
    EXPECT_NEAR(mass, area, 0.005 * area);
  }
}

TEST(Renderer, TenPixelTargetFollowsSubPixelMotion) {
  // The printed target at ~10 px: its darkness-weighted centroid must follow a 0.1 px
  // motion of its projection, the property the detector's sub-pixel accuracy rests on.
  const auto cam = distorted_camera(320, 240);
  const auto mount = tilted_mount();
  Scene s;
  s.ground.contrast = 0.0;
  s.ground.mean_albedo = 0.85;  // ground as white as the paper: only the arrow has weight
  s.target.kind = TargetPlacement::Kind::pattern;
  s.target.heading_rad = 0.7;
  Renderer r(cam, mount, s, exact_options());
  const double fx = cam.intrinsics().fx_px;
  Pose p;
  p.attitude = {4.0 * kDeg, -6.0 * kDeg, 20.0 * kDeg};
  p.uav_from_target_ned_m = {1.0, -2.0, -fx * s.target.spec.big_size_m / 10.0};
  const auto dark_centroid = [&](const Pose& q) {
    cv::Mat out;
    r.render({q, 1.0, Eigen::Vector2d::Zero(), 0}, out);
    cv::Mat w;
    cv::subtract(cv::Scalar(0.85), r.linear(), w);
    return image_centroid(w);
  };
  const auto proj = [&](const Pose& q) {
    return *geometry::project_ground_point(cam, mount, q.attitude, q.uav_from_target_ned_m, Eigen::Vector3d::Zero());
  };
  const double m_per_px = -p.uav_from_target_ned_m.z() / fx;
  const Eigen::Vector2d c0 = dark_centroid(p);
  for (const Eigen::Vector2d& step_px : {Eigen::Vector2d(0.1, 0.0), Eigen::Vector2d(0.0, 0.1), Eigen::Vector2d(0.23, -0.17)}) {
    Pose q = p;
    // Moving the UAV north moves the ground down the image at yaw ≈ 0; the exact image
    // motion comes from the projection, the step only needs to be sub-pixel.
    q.uav_from_target_ned_m.x() += step_px.y() * m_per_px;
    q.uav_from_target_ned_m.y() -= step_px.x() * m_per_px;
    const Eigen::Vector2d expected = proj(q) - proj(p);
    const Eigen::Vector2d got = dark_centroid(q) - c0;
    EXPECT_GT(expected.norm(), 0.05);
    EXPECT_LT((got - expected).norm(), 0.01) << "expected " << expected.transpose() << " got " << got.transpose();
  }
  // And it sits on the projected centre up to the perspective offset of a 10 px target.
  EXPECT_LT((c0 - proj(p)).norm(), 0.1);
}

TEST(Renderer, InterpolatedRaysMatchUndistortion) {
  const auto cam = distorted_camera(320, 240);
  Renderer r(cam, geometry::Mount{}, disk_scene(0.5), exact_options());
  const double fx = cam.intrinsics().fx_px;
  double worst_px = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double u = -0.5 + 320.0 * ((k * 0.6180339887) - std::floor(k * 0.6180339887));
    const double v = -0.5 + 240.0 * ((k * 0.7548776662) - std::floor(k * 0.7548776662));
    const Eigen::Vector2d a = r.interpolated_normalised(u, v);
    const Eigen::Vector2d b = cam.undistort_normalised({u, v});
    worst_px = std::max(worst_px, fx * (a - b).norm());
  }
  EXPECT_LT(worst_px, 1e-3);
}

TEST(Renderer, NadirPatternMatchesTargetRaster) {
  // Looking straight down without distortion, with yaw = target heading: image up is the
  // arrow's "up", so the rendered target must equal target::render_pattern.
  const auto cam = geometry::CameraModel::from_fov(240, 240, 60.0 * kDeg);
  Scene s;
  s.ground.contrast = 0.0;
  s.ground.mean_albedo = 1.0;
  s.target.kind = TargetPlacement::Kind::pattern;
  s.target.heading_rad = 40.0 * kDeg;
  s.target.black_albedo = 0.0;
  s.target.white_albedo = 1.0;
  Renderer r(cam, geometry::Mount{}, s, exact_options());
  // The 3 m target 150 px across: h = f · 3 / 150.
  const double f = cam.intrinsics().fx_px;
  const double h = f * s.target.spec.big_size_m / 150.0;
  Pose p;
  p.uav_from_target_ned_m = {0, 0, -h};
  p.attitude.yaw_rad = s.target.heading_rad;
  cv::Mat out;
  r.render({p, 1.0, Eigen::Vector2d::Zero(), 0}, out);
  const cv::Mat ref = target::render_pattern(s.target.spec, TargetKind::big, 150, 8);
  // cx = 119.5 is a pixel edge, so the target spans pixels 45 … 194 exactly.
  const cv::Mat roi = r.linear()(cv::Rect(45, 45, 150, 150)).clone();
  cv::Mat ref_f;
  ref.convertTo(ref_f, CV_32F, 1.0 / 255.0);
  cv::Mat diff;
  cv::absdiff(roi, ref_f, diff);
  EXPECT_LT(cv::mean(diff)[0], 0.01);
  // The pixel centred on the target is the darkest of the nested small arrow or the big one.
  EXPECT_LT(r.linear().at<float>(120, 120), 0.5f);
}

TEST(Renderer, SensorNoiseMatchesModel) {
  const auto cam = geometry::CameraModel::from_fov(200, 150, 70.0 * kDeg);
  Scene s;
  s.ground.contrast = 0.0;
  s.ground.mean_albedo = 0.5;
  s.target.kind = TargetPlacement::Kind::none;
  RenderOptions o;
  o.vignetting = 0.0;
  o.read_noise_dn = 2.0;
  o.shot_noise_dn = 0.1;
  Renderer r(cam, geometry::Mount{}, s, o);
  Pose p;
  cv::Mat out;
  r.render({p, 1.2, Eigen::Vector2d::Zero(), 99}, out);
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  const double signal = 1.2 * o.white_dn * 0.5;
  EXPECT_NEAR(mean[0], o.black_level_dn + signal, 0.1);
  // Quantisation adds 1/12 DN².
  const double expected_sd = std::sqrt(o.read_noise_dn * o.read_noise_dn + o.shot_noise_dn * signal + 1.0 / 12.0);
  EXPECT_NEAR(sd[0], expected_sd, 0.05 * expected_sd);
  // Another seed, another noise; the same seed, the same frame.
  cv::Mat again, other;
  r.render({p, 1.2, Eigen::Vector2d::Zero(), 99}, again);
  r.render({p, 1.2, Eigen::Vector2d::Zero(), 100}, other);
  EXPECT_EQ(cv::norm(out, again, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(out, other, cv::NORM_INF), 0.0);
}

TEST(Renderer, MotionBlurSmearsWithoutMovingTheCentroid) {
  const auto cam = geometry::CameraModel::from_fov(200, 150, 70.0 * kDeg);
  Renderer r(cam, geometry::Mount{}, disk_scene(0.3), exact_options());
  Pose p;
  p.uav_from_target_ned_m = {0.2, -0.3, -6.0};
  cv::Mat sharp, blurred;
  r.render({p, 1.0, Eigen::Vector2d::Zero(), 0}, sharp);
  r.render({p, 1.0, Eigen::Vector2d(6.0, -2.5), 0}, blurred);
  const auto centroid8 = [](const cv::Mat& m) {
    cv::Mat f;
    m.convertTo(f, CV_32F);
    f -= 4.0;  // black level
    return image_centroid(f);
  };
  EXPECT_LT((centroid8(sharp) - centroid8(blurred)).norm(), 0.05);
  const auto above_black = [](const cv::Mat& m) {
    cv::Mat f;
    m.convertTo(f, CV_32F, 1.0, -4.0);
    return cv::moments(f);
  };
  // Smeared along (6, −2.5): the blurred disk is wider along the motion, by the variance
  // of a uniform motion of length L (L²/12 = 3.5 px²).
  const cv::Moments ms = above_black(sharp), mb = above_black(blurred);
  const double dir_x = 6.0 / std::hypot(6.0, 2.5), dir_y = -2.5 / std::hypot(6.0, 2.5);
  const auto spread = [&](const cv::Moments& m) {
    const double mu20 = m.mu20 / m.m00, mu02 = m.mu02 / m.m00, mu11 = m.mu11 / m.m00;
    return dir_x * dir_x * mu20 + 2 * dir_x * dir_y * mu11 + dir_y * dir_y * mu02;
  };
  EXPECT_NEAR(spread(mb) - spread(ms), (6.0 * 6.0 + 2.5 * 2.5) / 12.0, 0.3);
  // The lens PSF adds σ² to the spread in every direction and keeps the centroid.
  RenderOptions o = exact_options();
  o.psf_sigma_px = 1.5;
  Renderer soft(cam, geometry::Mount{}, disk_scene(0.3), o);
  cv::Mat psf;
  soft.render({p, 1.0, Eigen::Vector2d::Zero(), 0}, psf);
  EXPECT_LT((centroid8(sharp) - centroid8(psf)).norm(), 0.05);
  const cv::Moments a = above_black(sharp), b = above_black(psf);
  EXPECT_NEAR(b.mu20 / b.m00 - a.mu20 / a.m00, 1.5 * 1.5, 0.1);
  EXPECT_NEAR(b.mu02 / b.m00 - a.mu02 / a.m00, 1.5 * 1.5, 0.1);
}

TEST(Renderer, ImageMotionOfAPureYawIsARotationAboutTheCentre) {
  const auto cam = geometry::CameraModel::from_fov(200, 150, 70.0 * kDeg);
  Pose a, b;
  a.uav_from_target_ned_m = b.uav_from_target_ned_m = {0, 0, -20};
  b.attitude.yaw_rad = 0.01;
  // The optical axis is the yaw axis: the centre's ground point does not move.
  EXPECT_LT(image_motion_px(cam, geometry::Mount{}, a, b).norm(), 1e-6);
  b.attitude = {0.0, 0.01, 0.0};  // nose up 0.01 rad: the scene moves down in the image
  const Eigen::Vector2d m = image_motion_px(cam, geometry::Mount{}, a, b);
  EXPECT_NEAR(m.y(), cam.intrinsics().fy_px * std::tan(0.01), 0.05);
  EXPECT_NEAR(m.x(), 0.0, 1e-6);
}

TEST(Renderer, AdaptiveSupersamplingStaysNearEdges) {
  const auto cam = geometry::CameraModel::from_fov(320, 240, 70.0 * kDeg);
  Scene s = make_default_scene(target::TargetSpec{}, 0.3, SceneOptions{});
  Renderer r(cam, geometry::Mount{}, s, RenderOptions{});
  Pose p;
  p.uav_from_target_ned_m = {1.0, -0.5, -40.0};
  cv::Mat out;
  r.render({p, 1.0, Eigen::Vector2d::Zero(), 1}, out);
  const RenderStats& st = r.stats();
  EXPECT_GT(st.pixels_supersampled, 0);
  EXPECT_LT(st.pixels_supersampled, 320 * 240 / 4) << "most pixels need one sample";
  EXPECT_GE(st.target_supersample, 2);
  // The target is in the image and dark at its centre (the arrow's body).
  const auto c = geometry::project_ground_point(cam, geometry::Mount{}, p.attitude, p.uav_from_target_ned_m,
                                                Eigen::Vector3d::Zero());
  ASSERT_TRUE(c && cam.in_image(*c));
  EXPECT_LT(out.at<std::uint8_t>(static_cast<int>(std::lround(c->y())), static_cast<int>(std::lround(c->x()))), 80);
}

TEST(Renderer, ThreadsGiveTheSameImage) {
  const auto cam = distorted_camera(320, 240);
  Scene s = make_default_scene(target::TargetSpec{}, 1.0, SceneOptions{5, true, true, true});
  RenderOptions one, two;
  two.threads = 2;
  Renderer r1(cam, tilted_mount(), s, one), r2(cam, tilted_mount(), s, two);
  Pose p;
  p.uav_from_target_ned_m = {0.5, 1.0, -15.0};
  p.attitude = {3.0 * kDeg, -2.0 * kDeg, 50.0 * kDeg};
  cv::Mat a, b;
  r1.render({p, 1.1, Eigen::Vector2d(1.5, 0.5), 7}, a);
  r2.render({p, 1.1, Eigen::Vector2d(1.5, 0.5), 7}, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_EQ(r1.stats().samples, r2.stats().samples);
}

TEST(Renderer, HorizonInViewRendersSkyAboveIt) {
  // Pitched up 60° at 20 m: with a 70° × 40° field the upper part of the image sees the sky.
  const auto cam = geometry::CameraModel::from_fov(160, 90, 70.0 * kDeg);
  Scene s = make_default_scene(target::TargetSpec{}, 0.0, SceneOptions{});
  RenderOptions o = exact_options();
  Renderer r(cam, geometry::Mount{}, s, o);
  Pose p;
  p.uav_from_target_ned_m = {0, 0, -20};
  p.attitude.pitch_rad = 75.0 * kDeg;  // camera axis 15° below the horizon
  cv::Mat out;
  r.render({p, 1.0, Eigen::Vector2d::Zero(), 0}, out);
  // Image up = body forward: the top row looks above the horizon, the bottom row at the ground.
  EXPECT_NEAR(r.linear().at<float>(0, 80), static_cast<float>(s.sky_albedo), 1e-6);
  EXPECT_LT(r.linear().at<float>(89, 80), 0.8f);
}

TEST(Scene, TextureHasItsContrastAndIsBandLimited) {
  GroundTexture g;
  g.contrast = 0.1;
  g.mean_albedo = 0.5;
  const TextureField f(g);
  const auto stats = [&](double footprint_m, double spacing_m) {
    double s = 0, s2 = 0;
    int n = 0;
    for (int i = 0; i < 200; ++i)
      for (int j = 0; j < 200; ++j) {
        const double v = f.albedo({i * spacing_m, j * spacing_m * 1.37}, footprint_m);
        s += v, s2 += v * v, ++n;
      }
    const double m = s / n;
    return std::make_pair(m, std::sqrt(s2 / n - m * m));
  };
  // Over a 2 km area every octave is sampled fairly; the contrast is the full-band σ.
  const auto [m_all, sd_all] = stats(0.0, 10.3);
  EXPECT_NEAR(m_all, 0.5, 0.03);
  EXPECT_NEAR(sd_all, 0.1, 0.025);
  // With a 5 m pixel footprint only octaves >= 7.5 m remain: less variance, same mean.
  const auto [m_coarse, sd_coarse] = stats(5.0, 10.3);
  EXPECT_NEAR(m_coarse, 0.5, 0.03);
  EXPECT_LT(sd_coarse, sd_all);
  // The split used by the renderer adds up to the whole.
  const Eigen::Vector2d p(12.3, -45.6);
  const int k = f.octaves_longer_than(2.0);
  EXPECT_GT(k, 0);
  EXPECT_NEAR(f.coarse(p, k) + f.band(p, 0.01, k), f.band(p, 0.01, 0), 1e-12);
}

}  // namespace
}  // namespace tvp::sim
