#include "tvp/fc/session.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace tvp::fc {

namespace {
constexpr std::size_t kArrivalRing = 256;  // > 2 s of 100 Hz
constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kNsPerMs = 1'000'000;
/// A second source of the same quantity is used only when the preferred one has been silent
/// this long (ATTITUDE over ATTITUDE_QUATERNION, the first height stream that arrived).
constexpr std::int64_t kSourceSwitchNs = 1'000'000'000;
/// A stream is delivered when it arrives at least at this fraction of the requested rate.
constexpr double kDeliveredFraction = 0.5;

std::string stream_name(link::FcStream s) {
  switch (s) {
    case link::FcStream::attitude: return "ATTITUDE";
    case link::FcStream::attitude_quaternion: return "ATTITUDE_QUATERNION";
    case link::FcStream::global_position_int: return "GLOBAL_POSITION_INT";
    case link::FcStream::altitude: return "ALTITUDE";
    case link::FcStream::vfr_hud: return "VFR_HUD";
    case link::FcStream::scaled_pressure: return "SCALED_PRESSURE";
    case link::FcStream::system_time: return "SYSTEM_TIME";
    case link::FcStream::local_position_ned: return "LOCAL_POSITION_NED";
  }
  return "?";
}

std::string fmt_hz(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

bool is_height(link::FcStream s) {
  return s == link::FcStream::altitude || s == link::FcStream::global_position_int;
}

/// A port as the outputs' byte sink, tagged with the fix's exposure time.
class PortSink final : public output::ByteSink {
 public:
  PortSink(Port* port, std::int64_t tag) : port_(port), tag_(tag) {}
  void write(std::span<const std::uint8_t> bytes) override { port_->send(bytes, tag_); }

 private:
  Port* port_;
  std::int64_t tag_;
};

}  // namespace

struct FcSession::Reader final : link::MavlinkSink {
  explicit Reader(FcSession& s) : session(s) {}
  FcSession& session;
  void on_heartbeat(const link::FcHeartbeat& hb) override {
    session.last_heartbeat_ns_ = session.rx_ns_;
    session.state_.autopilot = hb.autopilot;
  }
  void on_attitude(const AttitudeSample& a, link::AttitudeSource src) override { session.handle_attitude(a, src); }
  void on_height(const HeightSample& h, link::FcHeightSource src) override { session.handle_height(h, src); }
  void on_system_time(const link::FcSystemTime& t) override {
    session.note_arrival(link::FcStream::system_time, session.rx_ns_);
    session.utc_.offer(link::UtcSource::flight_controller, t.unix_ns, t.t_ns);
  }
  void on_pressure(const link::FcPressure&) override {
    session.note_arrival(link::FcStream::scaled_pressure, session.rx_ns_);
  }
  void on_local_position(const link::FcLocalPosition& p) override {
    session.note_arrival(link::FcStream::local_position_ned, session.rx_ns_);
    session.local_ = p;
  }
  void on_command_ack(const link::FcCommandAck& ack) override {
    session.requester_.on_ack(ack);
    if (session.fallback_) session.fallback_->on_ack(ack);
  }
  void on_timesync_request(std::int64_t fc_ts1) override {
    // Answered at once: the FC (PX4) estimates its offset from the delay of our reply.
    session.send_mavlink(session.outputs_->mavlink_encoder().timesync_reply(fc_ts1, session.rx_ns_, session.frame_),
                         0);
  }
  void on_fc_reboot() override {
    ++session.state_.reboots;
    session.outputs_->resend_origin();
    session.requester_.restart();
    if (session.fallback_) session.fallback_->restart();
    for (Delivery& d : session.deliveries_) d.requested_ns = -1;
    session.event(EventSink::Level::warning,
                  "FC clock restarted (reboot): time sync reset, streams requested again, origin sent again");
  }
};

FcSession::FcSession(const SessionConfig& config, Port* nmea, Port* mavlink, TelemetrySink& telemetry,
                     EventSink* events)
    : config_(config),
      nmea_(config.outputs.nmea ? nmea : nullptr),
      mavlink_(config.outputs.mavlink ? mavlink : nullptr),
      telemetry_(telemetry),
      events_(events),
      sink_(std::make_unique<Reader>(*this)),
      reader_(config.outputs.mavlink_config),
      outputs_(std::make_unique<output::FixOutputs>(config.outputs, config.origin)),
      utc_(config.outputs.utc),
      requester_(link::default_stream_requests()) {
  auto add = [this](link::FcStream s) {
    Delivery d;
    d.stream = s;
    d.arrivals.resize(kArrivalRing);
    deliveries_.push_back(std::move(d));
  };
  for (std::size_t i = 0; i < requester_.size(); ++i) add(requester_.request(i).stream);
  add(link::FcStream::attitude_quaternion);
  add(link::FcStream::local_position_ned);
}

FcSession::~FcSession() = default;

void FcSession::event(EventSink::Level level, const std::string& text) {
  if (events_) events_->event(level, text);
}

void FcSession::send_mavlink(std::size_t n, std::int64_t tag) {
  if (n == 0 || mavlink_ == nullptr) return;
  mavlink_->send(std::span<const std::uint8_t>(frame_.data(), n), tag);
}

FcSession::Delivery* FcSession::delivery(link::FcStream stream) {
  for (Delivery& d : deliveries_)
    if (d.stream == stream) return &d;
  return nullptr;
}

void FcSession::note_arrival(link::FcStream stream, std::int64_t rx_ns) {
  Delivery* d = delivery(stream);
  if (d == nullptr) return;
  d->arrivals[d->next] = rx_ns;
  d->next = (d->next + 1) % d->arrivals.size();
  d->count = std::min(d->count + 1, d->arrivals.size());
}

double FcSession::measured_hz(link::FcStream stream, std::int64_t now_ns) {
  const Delivery* d = delivery(stream);
  if (d == nullptr) return 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < d->count; ++k) n += now_ns - d->arrivals[k] <= config_.delivery_window_ns;
  return static_cast<double>(n) * static_cast<double>(kNsPerS) / static_cast<double>(config_.delivery_window_ns);
}

void FcSession::handle_attitude(const AttitudeSample& a, link::AttitudeSource source) {
  const int i = source == link::AttitudeSource::attitude ? 0 : 1;
  last_attitude_msg_ns_[i] = rx_ns_;
  note_arrival(i == 0 ? link::FcStream::attitude : link::FcStream::attitude_quaternion, rx_ns_);
  // One attitude stream feeds the pipeline: ATTITUDE, or the quaternion while ATTITUDE is silent.
  if (i == 1 && last_attitude_msg_ns_[0] >= 0 && rx_ns_ - last_attitude_msg_ns_[0] < kSourceSwitchNs) return;
  last_attitude_rx_ns_ = rx_ns_;
  ever_attitude_ = true;
  ++state_.attitude_samples;
  telemetry_.attitude(a, rx_ns_);
}

void FcSession::handle_height(const HeightSample& h, link::FcHeightSource source) {
  const int i = source == link::FcHeightSource::global_position_int_relative_alt ? 0 : 1;
  last_height_msg_ns_[i] = rx_ns_;
  note_arrival(i == 0 ? link::FcStream::global_position_int : link::FcStream::altitude, rx_ns_);
  // Both are the height above home; the first that arrives is used, the other only while
  // it is silent (two sources interleaved would make the height jitter).
  if (!height_source_) {
    height_source_ = source;
    event(EventSink::Level::info,
          std::string("height from ") + (i == 0 ? "GLOBAL_POSITION_INT.relative_alt" : "ALTITUDE.altitude_relative"));
  } else if (*height_source_ != source) {
    const int cur = *height_source_ == link::FcHeightSource::global_position_int_relative_alt ? 0 : 1;
    if (rx_ns_ - last_height_msg_ns_[cur] < kSourceSwitchNs) return;
    height_source_ = source;
  }
  ++state_.height_samples;
  telemetry_.height(h, rx_ns_);
}

void FcSession::on_bytes(std::span<const std::uint8_t> bytes, std::int64_t rx_ns) {
  rx_ns_ = rx_ns;
  reader_.feed(bytes, rx_ns, *sink_);
}

void FcSession::offer_kernel_clock(const link::KernelClockReading& reading) { utc_.offer(reading); }

std::optional<std::int64_t> FcSession::fc_offset_ns() const noexcept { return reader_.time_sync().offset_ns(); }

void FcSession::check_requester(link::StreamRequester& r, std::int64_t now_ns) {
  for (std::size_t i = 0; i < r.size(); ++i) {
    const link::StreamRequest& q = r.request(i);
    Delivery* d = delivery(q.stream);
    const double hz = measured_hz(q.stream, now_ns);
    const link::StreamRequester::State s = r.state(i);
    bool delivered = hz >= kDeliveredFraction * q.rate_hz;
    // Heights: either stream delivers them (ArduPilot sends GLOBAL_POSITION_INT, PX4 ALTITUDE).
    if (is_height(q.stream)) {
      const link::FcStream other =
          q.stream == link::FcStream::altitude ? link::FcStream::global_position_int : link::FcStream::altitude;
      delivered = delivered || measured_hz(other, now_ns) >= kDeliveredFraction * q.rate_hz;
    }
    const bool answered = s == link::StreamRequester::State::accepted || s == link::StreamRequester::State::gave_up;
    if (d != nullptr && answered && !delivered) {
      if (d->requested_ns < 0) d->requested_ns = now_ns;  // the grace period starts
      if (now_ns - d->requested_ns >= config_.delivery_grace_ns && r.request_again(q.stream)) {
        d->requested_ns = now_ns;
        if (d->re_requests++ == 0)
          event(EventSink::Level::warning, stream_name(q.stream) + " arrives at " + fmt_hz(hz) + " Hz, requested " +
                                               fmt_hz(q.rate_hz) + " Hz: asking again until it does (logged once)");
      }
    } else if (d != nullptr && delivered && d->re_requests > 0) {
      event(EventSink::Level::info, stream_name(q.stream) + " delivered at " + fmt_hz(hz) + " Hz after " +
                                        std::to_string(d->re_requests) + " repeated request(s)");
      d->re_requests = 0;
      d->requested_ns = -1;
    }
    state_.streams.push_back(StreamStatus{q.stream, q.rate_hz, hz, s, d ? d->re_requests : 0});
  }
}

void FcSession::check_delivery(std::int64_t now_ns) {
  state_.streams.clear();
  check_requester(requester_, now_ns);
  if (fallback_) check_requester(*fallback_, now_ns);
  // ATTITUDE refused: ask for the quaternion instead.
  if (!fallback_ && requester_.size() > 0 && requester_.request(0).stream == link::FcStream::attitude &&
      requester_.state(0) == link::StreamRequester::State::rejected) {
    fallback_.emplace(
        std::vector<link::StreamRequest>{{link::FcStream::attitude_quaternion, requester_.request(0).rate_hz}});
    event(EventSink::Level::notice, "ATTITUDE refused by the FC: requesting ATTITUDE_QUATERNION instead");
  }
}

void FcSession::check_staleness(std::int64_t now_ns) {
  state_.heartbeat = last_heartbeat_ns_ >= 0 && now_ns - last_heartbeat_ns_ <= config_.heartbeat_timeout_ns;
  state_.attitude_fresh = last_attitude_rx_ns_ >= 0 && now_ns - last_attitude_rx_ns_ <= config_.telemetry_stale_ns;
  if (!ever_attitude_) return;
  if (!state_.attitude_fresh && !stale_reported_) {
    stale_reported_ = true;
    event(EventSink::Level::warning, "FC attitude stale: none for " +
                                         std::to_string((now_ns - last_attitude_rx_ns_) / kNsPerMs) +
                                         " ms; no valid fix until it returns");
    status_text(link::StatusSeverity::warning, "tvp: FC telemetry stale, no fix");
  } else if (state_.attitude_fresh && stale_reported_) {
    stale_reported_ = false;
    event(EventSink::Level::notice, "FC attitude back");
    status_text(link::StatusSeverity::notice, "tvp: FC telemetry back");
  }
}

void FcSession::tick(std::int64_t now_ns) {
  if (mavlink_ != nullptr) {
    if (now_ns >= next_timesync_ns_) {
      send_mavlink(outputs_->mavlink_encoder().timesync_request(now_ns, frame_), 0);
      next_timesync_ns_ = now_ns + config_.timesync_period_ns;
    }
    for (link::StreamRequester* r : {&requester_, fallback_ ? &*fallback_ : nullptr}) {
      if (r == nullptr) continue;
      if (const auto q = r->due(now_ns))
        send_mavlink(outputs_->mavlink_encoder().set_message_interval(q->stream, q->rate_hz, frame_), 0);
    }
  }
  check_delivery(now_ns);
  check_staleness(now_ns);
  const link::TimeSync& ts = reader_.time_sync();
  state_.time_synced = ts.synced();
  state_.offset_ns = ts.offset_ns().value_or(0);
  state_.offset_uncertainty_ns = ts.uncertainty_ns();
  state_.utc_source = utc_.source();
  state_.nmea_epochs = outputs_->counters().nmea_epochs;
  state_.mavlink_frames = outputs_->counters().mavlink_frames;
}

std::int64_t FcSession::on_fix(const FixEvent& e) {
  const std::int64_t utc_ns = utc_.utc_ns(e.fix.t_ns);
  std::optional<Eigen::Vector3d> local;
  // PX4's LANDING_TARGET needs the FC's own local position at the fix time: the newest
  // LOCAL_POSITION_NED if it is recent, moved on by its velocity.
  if (local_ && std::llabs(e.fix.t_ns - local_->t_ns) <= config_.telemetry_stale_ns)
    local = local_->ned_m + local_->ned_mps * (static_cast<double>(e.fix.t_ns - local_->t_ns) * 1e-9);
  const std::int64_t tag = e.measure_latency ? e.fix.t_ns : 0;
  PortSink nmea(nmea_, tag), mav(mavlink_, tag);
  outputs_->on_fix(e.fix, e.attitude_at_fix, utc_ns, local, nmea_ ? &nmea : nullptr, mavlink_ ? &mav : nullptr);
  ++state_.fixes;
  state_.nmea_epochs = outputs_->counters().nmea_epochs;
  state_.mavlink_frames = outputs_->counters().mavlink_frames;
  return utc_ns;
}

void FcSession::status_text(link::StatusSeverity severity, std::string_view text) {
  if (!config_.statustext || mavlink_ == nullptr) return;
  send_mavlink(outputs_->mavlink_encoder().statustext(severity, text, frame_), 0);
  ++state_.statustexts;
}

void FcSession::reconfigure(const output::OutputsConfig& outputs) {
  output::OutputsConfig c = outputs;
  // What cannot change while the ports are open stays as it was.
  c.nmea = config_.outputs.nmea;
  c.mavlink = config_.outputs.mavlink;
  c.nmea_port = config_.outputs.nmea_port;
  c.mavlink_port = config_.outputs.mavlink_port;
  c.mavlink_config.system_id = config_.outputs.mavlink_config.system_id;
  c.mavlink_config.component_id = config_.outputs.mavlink_config.component_id;
  c.mavlink_config.fc_system_id = config_.outputs.mavlink_config.fc_system_id;
  c.mavlink_config.fc_component_id = config_.outputs.mavlink_config.fc_component_id;
  outputs_ = std::make_unique<output::FixOutputs>(c, config_.origin);  // sends the origin again
  config_.outputs = c;
}

}  // namespace tvp::fc
