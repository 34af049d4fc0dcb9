#include "tvp/pipeline/telemetry_buffer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace tvp::pipeline {
namespace {

template <class Vec, class Sample>
void insert_sorted(Vec& v, std::size_t capacity, const Sample& s) {
  auto it = std::upper_bound(v.begin(), v.end(), s.t_ns, [](std::int64_t t, const auto& e) { return t < e.t_ns; });
  if (it != v.begin() && std::prev(it)->t_ns == s.t_ns) {
    *std::prev(it) = s;
    return;
  }
  if (v.size() >= capacity) {
    if (it == v.begin()) return;  // older than everything kept: no use any more
    v.erase(v.begin());           // within the reserved capacity: no reallocation
    it = std::upper_bound(v.begin(), v.end(), s.t_ns, [](std::int64_t t, const auto& e) { return t < e.t_ns; });
  }
  v.insert(it, s);
}

}  // namespace

TelemetryBuffer::TelemetryBuffer(const TelemetryParams& params, std::size_t capacity)
    : params_(params), capacity_(std::max<std::size_t>(capacity, 2)) {
  att_.reserve(capacity_);
  hgt_.reserve(capacity_);
}

bool TelemetryBuffer::push(const AttitudeSample& sample) {
  constexpr double kPi = 3.14159265358979323846;
  const bool plausible = std::abs(sample.roll_rad) <= kPi && std::abs(sample.pitch_rad) <= kPi / 2 &&
                         std::abs(sample.yaw_rad) <= 2 * kPi;  // false for NaN too
  if (!plausible) {
    ++rejected_;
    return false;
  }
  const geometry::Attitude a{sample.roll_rad, sample.pitch_rad, sample.yaw_rad};
  Eigen::Quaterniond q(geometry::body_to_ned(a));
  q.normalize();
  insert_sorted(att_, capacity_, Att{sample.t_ns, q, a});
  return true;
}

bool TelemetryBuffer::push(const HeightSample& sample) {
  if (!(sample.height_m >= kMinHeightM && sample.height_m <= kMaxHeightM)) {  // NaN fails too
    ++rejected_;
    return false;
  }
  insert_sorted(hgt_, capacity_, sample);
  return true;
}

void TelemetryBuffer::clear() noexcept {
  att_.clear();
  hgt_.clear();
}

AttitudeAt TelemetryBuffer::attitude_at(std::int64_t frame_t_ns) const noexcept {
  AttitudeAt out;
  if (att_.empty()) return out;
  const std::int64_t t = frame_t_ns + params_.latency_ns;
  auto it = std::lower_bound(att_.begin(), att_.end(), t, [](const Att& e, std::int64_t v) { return e.t_ns < v; });

  if (params_.attitude_mode == AttitudeMode::latest) {
    if (it != att_.end() && it->t_ns == t) {
      out.status = FixStatus::ok;
      out.attitude = it->att;
      return out;
    }
    if (it == att_.begin()) return out;
    const Att& a = *std::prev(it);
    out.status = (t - a.t_ns > params_.max_gap_ns) ? FixStatus::telemetry_gap : FixStatus::ok;
    out.attitude = a.att;
    return out;
  }

  if (it == att_.end()) return out;  // newer than the newest sample: wait or give up
  if (it->t_ns == t) {
    out.status = FixStatus::ok;
    out.attitude = it->att;
    return out;
  }
  if (it == att_.begin()) return out;  // older than the oldest sample
  const Att& a = *std::prev(it);
  const Att& b = *it;
  if (b.t_ns - a.t_ns > params_.max_gap_ns) {
    out.status = FixStatus::telemetry_gap;
    return out;
  }
  const double s = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  // Slerp on the unit quaternions: the shortest rotation between the samples, so a yaw
  // crossing ±180° interpolates through 180°, not through 0°.
  const Eigen::Quaterniond q = a.q_nb.slerp(s, b.q_nb);
  out.status = FixStatus::ok;
  out.attitude = geometry::attitude_from_rotation(q.toRotationMatrix());
  return out;
}

HeightAt TelemetryBuffer::height_at(std::int64_t frame_t_ns) const noexcept {
  HeightAt out;
  if (hgt_.empty()) return out;
  out.available = true;
  const std::int64_t t = frame_t_ns + params_.latency_ns;
  auto it = std::lower_bound(hgt_.begin(), hgt_.end(), t,
                             [](const HeightSample& e, std::int64_t v) { return e.t_ns < v; });
  if (it != hgt_.end() && it->t_ns == t) {
    out.fresh = true;
    out.height_m = it->height_m;
    return out;
  }
  if (it == hgt_.end()) {
    const HeightSample& a = hgt_.back();
    out.height_m = a.height_m;
    out.fresh = t - a.t_ns <= params_.baro_stale_ns;
    return out;
  }
  if (it == hgt_.begin()) {
    out.height_m = it->height_m;
    out.fresh = it->t_ns - t <= params_.baro_stale_ns;
    return out;
  }
  const HeightSample& a = *std::prev(it);
  const HeightSample& b = *it;
  const double s = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  out.height_m = a.height_m + s * (b.height_m - a.height_m);
  out.fresh = std::min(t - a.t_ns, b.t_ns - t) <= params_.baro_stale_ns;
  return out;
}

}  // namespace tvp::pipeline
