// The Detector façade: owns every buffer (sized here, once) and runs the steps of
// detector_internal.hpp in the order of src/detector/README.md for each frame.
#include "tvp/detector/detector.hpp"

#include <stdexcept>
#include <string>

#include "detector_internal.hpp"

namespace tvp::detector {

void validate(const DetectorParams& p) {
  check_params(p);
  if (p.decimate != 1 && p.decimate != 2 && p.decimate != 4 && p.decimate != 8) {
    throw ParamError("decimate", "expected 1, 2, 4 or 8, got " + std::to_string(p.decimate));
  }
  if (!(p.min_fill < p.max_fill)) {
    throw ParamError("min_fill", "must be less than max_fill (" + number_text(p.max_fill) + "), got " +
                                     number_text(p.min_fill));
  }
  if (!(p.coarse_step_deg >= p.angle_step_deg)) {
    throw ParamError("coarse_step_deg", "must be at least angle_step_deg (" + number_text(p.angle_step_deg) +
                                            "), got " + number_text(p.coarse_step_deg));
  }
}

namespace {

/// The parameters after validation, with max_size_px 0 resolved to the frame's larger side.
DetectorParams checked(const target::TargetSpec& spec, const DetectorParams& params, int width_px, int height_px) {
  target::validate(spec);
  validate(params);
  if (width_px < 16 || height_px < 16) {
    throw std::invalid_argument("Detector: a " + std::to_string(width_px) + "×" + std::to_string(height_px) +
                                " px frame is too small (at least 16×16 px)");
  }
  DetectorParams p = params;
  if (p.max_size_px <= 0.0) p.max_size_px = static_cast<double>(std::max(width_px, height_px));
  return p;
}

}  // namespace

struct Detector::Impl {
  Impl(const target::TargetSpec& spec_in, const DetectorParams& params, int width_px, int height_px)
      : p(checked(spec_in, params, width_px, height_px)),
        spec(spec_in),
        width(width_px),
        height(height_px),
        seg(p, width_px, height_px),
        bank(p, spec_in),
        cand_idx(seg.max_components()),
        verified(static_cast<std::size_t>(p.max_candidates)) {
    reset();
  }

  void reset() {
    track = internal::TrackState{};
    sw.reset();
    n_verified = 0;
    det = Detection{};
  }

  bool accepts(const cv::Mat& grey) const noexcept {
    return grey.type() == CV_8UC1 && grey.cols == width && grey.rows == height && grey.data != nullptr;
  }
  const Detection& detect(const cv::Mat& grey, double height_hint_m) noexcept;

  DetectorParams p;
  target::TargetSpec spec;
  int width, height;
  internal::Segmenter seg;
  internal::Seeder seeder;
  internal::TemplateBank bank;
  std::vector<std::int32_t> cand_idx;         // components that passed the prefilters
  std::vector<internal::Candidate> verified;  // candidates of the frame that passed verification
  int n_verified = 0;
  internal::TrackState track;
  internal::TargetSwitch sw;
  Detection det;
};

const Detection& Detector::Impl::detect(const cv::Mat& grey, double height_hint_m) noexcept {
  using internal::Clock;
  using internal::ms_since;
  const auto t_start = Clock::now();
  det.timings = StageTimings{};
  if (!accepts(grey)) {
    // A programming or capture error the frame's source should have caught: no target,
    // never a stale one, and the tracking state moves on as for a frame without it.
    det.frame_ok = false;
    det.found = false;
    det.target = TargetKind::none;
    det.score = 0;
    det.mode = SearchMode::full;
    det.search_region = cv::Rect();
    det.switch_ratio = 0;
    det.big_cut_by_border = false;
    n_verified = 0;
    internal::update_track(track, nullptr, TargetKind::none);
    det.timings.total_ms = ms_since(t_start);
    return det;
  }
  det.frame_ok = true;
  const double ratio_bs = spec.big_size_m / spec.small_size_m;

  // ---- 1. search region (§3.2.4–3.2.5) ----
  const internal::SearchPlan plan =
      internal::plan_search(track, sw.use_small(), p, ratio_bs, width, height, seg.capacity());
  det.mode = plan.mode;
  det.search_region = plan.region;
  det.timings.decimation = plan.decimation;
  // The learned threshold (while locked): the midpoint of the target's own levels.
  const bool use_learned = p.threshold_mode == ThresholdMode::learned && track.locked && track.last_found &&
                           track.last_white_dn - track.last_black_dn >= p.min_contrast_dn;
  const int learned_threshold =
      use_learned ? static_cast<int>(std::lround(0.5 * (track.last_white_dn + track.last_black_dn))) : -1;

  // ---- 2–7. segmentation and candidate verification, main pass then the small pass ----
  seg.run(grey, plan.region, plan.decimation, learned_threshold, det.timings);
  n_verified = 0;
  internal::VerifyContext ctx{grey, p, spec, seg, seeder, bank, cand_idx, verified, n_verified, det.timings};
  internal::verify_components(ctx, plan.region, plan.decimation, plan.size_lo_px, plan.size_hi_px);
  if (plan.small_pass) {
    seg.run(grey, plan.small_region, plan.small_decimation, learned_threshold, det.timings);
    const double s_small = plan.big_side_px / ratio_bs;
    internal::verify_components(ctx, plan.small_region, plan.small_decimation, s_small / p.track_size_tolerance,
                                s_small * p.track_size_tolerance);
  }

  // ---- 8–9. which target, the eq. 6 switch ----
  const auto t_classify = Clock::now();
  const internal::TargetChoice choice =
      internal::choose_target(verified.data(), n_verified, p, spec, height_hint_m, track, sw, width, height);
  det.switch_ratio = choice.switch_ratio;
  det.big_cut_by_border = choice.big_cut_by_border;
  track.last_ratio = choice.switch_ratio;
  det.timings.matched = n_verified;
  det.timings.match_ms += ms_since(t_classify);  // classification and selection count as matching

  if (choice.chosen >= 0) {
    const internal::Candidate& cd = verified[static_cast<std::size_t>(choice.chosen)];
    det.found = true;
    det.target = choice.kind;
    det.centre_px = cd.centre_px;
    det.angle_rad = cd.angle_rad;
    det.size_px = cd.size_px;
    det.area_px2 = cd.size_px * cd.size_px;
    det.score = cd.score;
    det.white_dn = cd.white;
    det.black_dn = cd.black;
    internal::update_track(track, &cd, choice.kind);
  } else {
    det.found = false;
    det.target = TargetKind::none;
    det.score = 0;
    internal::update_track(track, nullptr, TargetKind::none);
  }
  det.timings.total_ms = ms_since(t_start);
  return det;
}

Detector::Detector(const target::TargetSpec& spec, const DetectorParams& params, int width_px, int height_px)
    : impl_(std::make_unique<Impl>(spec, params, width_px, height_px)) {}
Detector::~Detector() = default;
Detector::Detector(const Detector& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
Detector& Detector::operator=(const Detector& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
Detector::Detector(Detector&& other) noexcept = default;
Detector& Detector::operator=(Detector&& other) noexcept = default;

bool Detector::accepts(const cv::Mat& grey) const noexcept { return impl_->accepts(grey); }
const Detection& Detector::detect(const cv::Mat& grey, double height_hint_m) noexcept {
  return impl_->detect(grey, height_hint_m);
}
void Detector::reset() { impl_->reset(); }
const DetectorParams& Detector::params() const noexcept { return impl_->p; }
cv::Mat Detector::template_image(int k) const { return impl_->bank.image(k); }
int Detector::template_count() const noexcept { return impl_->bank.count(); }

}  // namespace tvp::detector
