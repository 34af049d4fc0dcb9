// Step 7 (README): the perspective refinement. The similarity pose (centre, angle, size)
// predicts each of the arrow's 7 edges in the image; along each edge's normal the crossing
// of the level midway between black and white is found with sub-pixel interpolation (a
// symmetric blur moves it by nothing), lines are fitted (total least squares), adjacent
// lines intersect in the 7 vertices, and the homography from the unit pattern to the image
// follows by a normalised DLT. Fixed-size Eigen types: no allocation.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

bool fit_line(const double (*pts)[2], int np, Eigen::Vector3d& line) noexcept {
  double mx = 0, my = 0;
  for (int i = 0; i < np; ++i) {
    mx += pts[i][0];
    my += pts[i][1];
  }
  mx /= np;
  my /= np;
  double sxx = 0, sxy = 0, syy = 0;
  for (int i = 0; i < np; ++i) {
    const double dx = pts[i][0] - mx, dy = pts[i][1] - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  // Line normal = eigenvector of the smaller eigenvalue of the scatter matrix.
  const double ang = 0.5 * std::atan2(2 * sxy, sxx - syy);  // direction of the line
  const Eigen::Vector2d ln(-std::sin(ang), std::cos(ang));
  const double lam_small = 0.5 * (sxx + syy) - std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
  if (lam_small / np > 1.0) return false;  // points scatter > 1 px rms off the line
  line = Eigen::Vector3d(ln.x(), ln.y(), -(ln.x() * mx + ln.y() * my));
  return true;
}

bool fit_homography(const double (&pattern)[7][2], const Eigen::Vector2d (&image)[7], NormalisedHomography& out) noexcept {
  // Normalised DLT (the pattern is already unit-scaled; normalise the image points).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& v : image) mean += v;
  mean /= 7.0;
  double spread = 0;
  for (const auto& v : image) spread += (v - mean).norm();
  spread /= 7.0;
  if (!(spread > 0)) return false;
  const double k = 1.0 / spread;
  Eigen::Matrix<double, 14, 9> M;
  for (int i = 0; i < 7; ++i) {
    const double X = pattern[i][0], Y = pattern[i][1];
    const double x = (image[i].x() - mean.x()) * k, y = (image[i].y() - mean.y()) * k;
    M.row(2 * i) << X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x;
    M.row(2 * i + 1) << 0, 0, 0, X, Y, 1, -y * X, -y * Y, -y;
  }
  const Eigen::Matrix<double, 9, 9> MtM = M.transpose() * M;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(MtM);
  const Eigen::Matrix<double, 9, 1> h = es.eigenvectors().col(0);
  out.H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  out.k = k;
  out.mean = mean;
  return true;
}

Eigen::Vector2d NormalisedHomography::map(double X, double Y) const noexcept {
  const Eigen::Vector3d q = H * Eigen::Vector3d(X, Y, 1);
  return Eigen::Vector2d(q.x() / q.z() / k + mean.x(), q.y() / q.z() / k + mean.y());
}

Eigen::Matrix3d NormalisedHomography::pattern_to_image() const noexcept {
  Eigen::Matrix3d T_inv;
  T_inv << 1.0 / k, 0, mean.x(), 0, 1.0 / k, mean.y(), 0, 0, 1;
  return T_inv * H;
}

bool refine_homography(const cv::Mat& grey, int edge_samples, Candidate& cand) noexcept {
  constexpr double a = target::kArrowHalf, w = target::kShaftHalfWidth;
  constexpr double V[7][2] = {{0, a}, {-a, 0}, {-w, 0}, {-w, -a}, {w, -a}, {w, 0}, {a, 0}};
  const double s = cand.size_px, th = cand.angle_rad;
  const Eigen::Vector2d r_hat(std::cos(th), std::sin(th)), u_hat(std::sin(th), -std::cos(th));
  const auto to_img = [&](double x, double y) -> Eigen::Vector2d { return cand.centre_px + s * (x * r_hat + y * u_hat); };
  const double level = 0.5 * (cand.white + cand.black);
  // Search ±range along the normal: inside the white margin (0.12 s) and past the
  // similarity model's error under perspective.
  const double range = std::min(0.09 * s, 0.04 * s + 4.0);
  const double step = 0.5;
  const int n_steps = static_cast<int>(range / step);
  const int ns = std::clamp(edge_samples, 3, 32);
  Eigen::Vector3d lines[7];
  for (int e = 0; e < 7; ++e) {
    const Eigen::Vector2d A = to_img(V[e][0], V[e][1]);
    const Eigen::Vector2d B = to_img(V[(e + 1) % 7][0], V[(e + 1) % 7][1]);
    const Eigen::Vector2d dir = (B - A).normalized();
    // Vertices run counter-clockwise in pattern axes (y up) = clockwise in the image
    // (y down): the outward normal is the edge direction rotated by −90° in the image.
    const Eigen::Vector2d nrm(-dir.y(), dir.x());
    double pts[32][2];
    int np = 0;
    for (int q_sample = 0; q_sample < ns; ++q_sample) {
      const double t = 0.15 + 0.7 * (q_sample + 0.5) / ns;
      const Eigen::Vector2d p0 = A + t * (B - A);
      // Walk outwards from the inner end; the first dark→light crossing is the edge.
      double prev = sample_bilinear(grey, p0.x() - n_steps * step * nrm.x(), p0.y() - n_steps * step * nrm.y());
      if (prev >= level) continue;  // inner end not dark: edge not where predicted
      for (int q = -n_steps + 1; q <= n_steps; ++q) {
        const double d = q * step;
        const double v = sample_bilinear(grey, p0.x() + d * nrm.x(), p0.y() + d * nrm.y());
        if (v >= level) {
          const double frac = (level - prev) / (v - prev);
          const double dd = d - step + frac * step;
          pts[np][0] = p0.x() + dd * nrm.x();
          pts[np][1] = p0.y() + dd * nrm.y();
          ++np;
          break;
        }
        prev = v;
      }
    }
    if (np < std::max(3, ns / 2)) return false;
    if (!fit_line(pts, np, lines[e])) return false;
  }
  // Vertex i = intersection of edge i−1 and edge i.
  Eigen::Vector2d img_v[7];
  for (int i = 0; i < 7; ++i) {
    const Eigen::Vector3d x = lines[(i + 6) % 7].cross(lines[i]);
    if (std::abs(x.z()) < 1e-9) return false;
    img_v[i] = x.hnormalized();
    if ((img_v[i] - to_img(V[i][0], V[i][1])).norm() > 0.12 * s + 3.0) return false;
  }
  NormalisedHomography nh;
  if (!fit_homography(V, img_v, nh)) return false;
  const Eigen::Vector2d c = nh.map(0, 0);
  const Eigen::Vector2d up = nh.map(0, 0.01) - c;
  if (!c.allFinite() || (c - cand.centre_px).norm() > 0.05 * s + 1.0) return false;
  // Apparent side: square root of the projected extent's area (shoelace).
  const Eigen::Vector2d q0 = nh.map(-0.5, -0.5), q1 = nh.map(0.5, -0.5), q2 = nh.map(0.5, 0.5), q3 = nh.map(-0.5, 0.5);
  const double area = 0.5 * std::abs((q0.x() * q1.y() - q1.x() * q0.y()) + (q1.x() * q2.y() - q2.x() * q1.y()) +
                                     (q2.x() * q3.y() - q3.x() * q2.y()) + (q3.x() * q0.y() - q0.x() * q3.y()));
  cand.centre_px = c;
  cand.angle_rad = std::atan2(up.x(), -up.y());
  cand.size_px = std::sqrt(area);
  cand.corners[0] = q0;
  cand.corners[1] = q1;
  cand.corners[2] = q2;
  cand.corners[3] = q3;
  cand.homography = nh.pattern_to_image();
  cand.has_corners = true;
  return true;
}

}  // namespace tvp::detector::internal
