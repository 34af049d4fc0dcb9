#pragma once
// Ray-casting renderer: for every output pixel, rays through sub-pixel positions are
// undistorted with the camera model (so the lens distortion is exact), rotated into NED
// with the same mount and lever-arm conventions as tvp::geometry (camera at
// uav + R_nb·T, ray = R_nb·R_bc·ray_cam), intersected with the ground plane z = 0 and
// shaded from the Scene. Antialiasing is adaptive: pixels whose ground footprint reaches
// an edge of the target, a shape or a shadow are supersampled (the target with up to
// max_supersample² samples), all others take one band-limited sample.
//
// Sensor model applied afterwards, in this order: vignetting, motion blur (a line kernel
// along the image motion during the exposure, centred so it does not move the centroid),
// the lens PSF (optional Gaussian), gain, read + shot noise, 8-bit quantisation with clipping.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tvp/geometry/attitude.hpp"
#include "tvp/geometry/camera.hpp"
#include "tvp/sim/scene.hpp"

namespace tvp::sim {

/// Where the UAV is: centre of mass relative to the target (NED, metres) and its attitude.
struct Pose {
  Eigen::Vector3d uav_from_target_ned_m = Eigen::Vector3d(0, 0, -10);
  geometry::Attitude attitude;
};

struct RenderOptions {
  /// The target is supersampled so that its side gets at least this many samples across
  /// (a 10 px target gets max_supersample per pixel axis, a 500 px one 2).
  int target_samples_across = 200;
  /// Upper bound of the per-axis supersampling factor (samples = factor²).
  int max_supersample = 8;
  /// Per-axis factor for pixels on an edge of a shape or a shadow.
  int edge_supersample = 3;
  /// Digital number of albedo 1 at gain 1 (headroom above for gain increases).
  double white_dn = 230.0;
  double black_level_dn = 4.0;
  /// Noise: σ² = read_noise_dn² + shot_noise_dn · signal_dn (photon noise in DN units).
  double read_noise_dn = 1.0;
  double shot_noise_dn = 0.05;
  /// Relative brightness loss at the image corners (1 − vignetting · ρ², ρ = 1 at a corner).
  double vignetting = 0.2;
  /// Optics' point-spread function, Gaussian σ in pixels (0 = perfectly sharp lens).
  double psf_sigma_px = 0.0;
  /// Rows are split into this many bands rendered in parallel (1 = no threads).
  int threads = 1;
};

/// What changes from frame to frame besides the pose.
struct FrameParams {
  Pose pose;
  /// Exposure × analogue gain relative to nominal (auto-exposure steps, clouds).
  double gain = 1.0;
  /// Image motion of the scene during the exposure, pixels (motion blur).
  Eigen::Vector2d blur_px = Eigen::Vector2d::Zero();
  /// Seed of this frame's sensor noise.
  std::uint64_t noise_seed = 0;
};

struct RenderStats {
  double render_ms = 0.0;      ///< ray casting and shading, wall clock
  double render_cpu_ms = 0.0;  ///< the same, CPU time summed over the render threads
  double sensor_ms = 0.0;  ///< blur, noise, quantisation
  long pixels_supersampled = 0;
  long samples = 0;
  int target_supersample = 0;  ///< per-axis factor used on the target this frame (0: not in view)
};

class Renderer {
 public:
  /// Precomputes each pixel's undistorted ray (centres and corners) once: they do not
  /// change between frames. Allocates every image buffer here; the per-pixel work of
  /// render() does not allocate (thread start-up with threads > 1 and OpenCV's blur filters
  /// may use small temporary buffers).
  Renderer(const geometry::CameraModel& camera, const geometry::Mount& mount, Scene scene,
           const RenderOptions& options);

  /// Renders one frame into out (CV_8UC1, width × height; (re)allocated only if needed).
  void render(const FrameParams& frame, cv::Mat& out);
  /// The noise-free, unblurred, ungained image of the last render(): albedo × light ×
  /// vignetting, CV_32FC1. Tests measure geometry on it.
  const cv::Mat& linear() const noexcept { return linear_; }
  const RenderStats& stats() const noexcept { return stats_; }

  const geometry::CameraModel& camera() const noexcept { return camera_; }
  const geometry::Mount& mount() const noexcept { return mount_; }
  const Scene& scene() const noexcept { return scene_; }
  const RenderOptions& options() const noexcept { return options_; }

  /// Normalised undistorted coordinates at a sub-pixel position, bilinear between the
  /// precomputed pixel-corner rays (exposed so tests can bound its error against
  /// CameraModel::undistort_normalised).
  Eigen::Vector2d interpolated_normalised(double u_px, double v_px) const noexcept;

 private:
  // An object reduced to what the per-pixel loop needs (trig precomputed).
  struct Object {
    enum class Type : std::uint8_t { target, shape, shadow } type;
    ShapeKind kind;
    int index;  // into scene_.shapes / shadows
    Eigen::Vector2d centre;
    double cos_h, sin_h;
    double half_len, half_wid, radius, inner_radius;
    double albedo, texture_mix;
    double darkness, penumbra_m;
    std::array<Eigen::Vector2d, 4> outline;  // ground-plane box enclosing it, NED
  };
  struct ActiveObject {
    int object;
    int u0, u1, v0, v1;  // inclusive pixel bounding box
    int supersample;
  };
  struct FrameGeometry {
    Eigen::Matrix3d R_nc;
    Eigen::Vector3d cam_ned;
    double cam_height_m;
  };

  void build_objects();
  void activate_objects(const FrameGeometry& g);
  void render_rows(const FrameGeometry& g, int v_begin, int v_end, int thread, RenderStats& st);
  double shade(const Eigen::Vector2d& ne, double ground, const int* cand, int n_cand) const noexcept;
  double object_sd(const Object& o, const Eigen::Vector2d& ne) const noexcept;
  double target_reflectance(const Eigen::Vector2d& ne) const noexcept;
  bool target_uniform_in_pixel(const FrameGeometry& g, int u, int v, const Eigen::Vector2d& centre_ne,
                               double fp_max) const noexcept;
  void apply_sensor(const FrameParams& frame, cv::Mat& out);

  geometry::CameraModel camera_;
  geometry::Mount mount_;
  Scene scene_;
  RenderOptions options_;
  TextureField texture_;
  int W_, H_;
  std::vector<double> centre_xy_;   // 2·W·H, normalised undistorted coordinates of pixel centres
  std::vector<double> corner_xy_;   // 2·(W+1)·(H+1), of pixel corners (u − ½, v − ½)
  std::vector<float> pixel_size_;   // W·H, side of the pixel in the normalised plane
  std::vector<double> row_y_min_, row_y_max_, col_x_min_, col_x_max_;
  double max_pixel_size_ = 0.0;
  double target_min_feature_m_ = 0.0;
  double target_cos_ = 1.0, target_sin_ = 0.0;
  std::vector<Object> objects_;
  std::vector<ActiveObject> active_;
  struct RowScratch {
    std::vector<double> p, fp_max, fp_tex, coarse;  // per pixel of one row
  };
  std::vector<std::vector<int>> row_cand_, pix_cand_;  // per-thread scratch
  std::vector<RowScratch> row_scratch_;
  cv::Mat vignette_;   // CV_32FC1
  cv::Mat linear_;     // CV_32FC1
  cv::Mat blurred_;    // CV_32FC1
  cv::Mat psf_;        // CV_32FC1
  cv::Mat noise_;      // CV_32FC1
  cv::Mat kernel_;     // CV_32FC1, motion blur
  RenderStats stats_;
};

/// The image motion (pixels) of the ground point seen at the image centre between two
/// poses: the blur vector of an exposure spanning them.
Eigen::Vector2d image_motion_px(const geometry::CameraModel& camera, const geometry::Mount& mount,
                                const Pose& start, const Pose& end) noexcept;

}  // namespace tvp::sim
