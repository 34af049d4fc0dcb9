#include "recorder.hpp"

#include <pthread.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "part_writer.hpp"

namespace tvp::daemon {

namespace fs = std::filesystem;

namespace {

/// Events between the processing thread and the recorder: about 10 s of 30 Hz frames and
/// 60 Hz telemetry; the frames themselves are bounded by the slots.
constexpr std::size_t kEvents = 1024;
constexpr std::size_t kUtcEntries = 64;
/// How long after a frame's processing the recorder waits for the UTC its fix was sent
/// with (the I/O thread's hand-over takes microseconds; this covers a busy scheduler), ns.
constexpr std::int64_t kUtcWaitNs = 100'000'000;
/// Telemetry is written in time order once it is this much older than the newest sample
/// (FC streams arrive in order; ATTITUDE and heights are stamped independently).
constexpr std::int64_t kTelemetryReorderNs = 1'000'000'000;
/// Samples written at the start of a part after a split or a resume: the pipeline's
/// telemetry at that moment (TelemetryBuffer keeps less than this per stream).
constexpr std::size_t kRecentTelemetry = runloop::RunLoop::kHistorySamples;
constexpr std::int64_t kCheckPeriodNs = 1'000'000'000;
/// ... and whenever the part's video has grown by this share of min_free_mb since.
constexpr double kCheckReserveShare = 0.25;
constexpr std::int64_t kRetryAfterFailureNs = 5'000'000'000;
/// Recording resumes once the free space is this factor above min_free_mb (no flapping).
constexpr double kResumeFactor = 1.1;
constexpr double kBytesPerMb = 1024.0 * 1024.0;

std::int64_t mono_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double free_mb(const std::string& dir) {
  struct statvfs v {};
  if (::statvfs(dir.c_str(), &v) != 0) return -1.0;
  return static_cast<double>(v.f_bavail) * static_cast<double>(v.f_frsize) / kBytesPerMb;
}

std::string session_name() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  std::tm tm{};
  gmtime_r(&ts.tv_sec, &tm);
  char b[64];
  std::strftime(b, sizeof b, "tvpd-%Y%m%dT%H%M%SZ", &tm);
  return b;
}

bool by_time(const runloop::FedSample& a, const runloop::FedSample& b) {
  const std::int64_t ta = a.attitude ? a.att.t_ns : a.hgt.t_ns, tb = b.attitude ? b.att.t_ns : b.hgt.t_ns;
  return ta != tb ? ta < tb : a.rx_ns < b.rx_ns;
}
std::int64_t t_of(const runloop::FedSample& s) { return s.attitude ? s.att.t_ns : s.hgt.t_ns; }

}  // namespace

Recorder::Recorder(Setup setup, Log& log)
    : setup_(std::move(setup)), log_(log), ring_(kEvents), utc_ring_(kUtcEntries) {
  for (int i = 0; i < setup_.params.queue_frames; ++i)
    slots_.emplace_back(setup_.height_px, setup_.width_px, CV_8UC1);
  slot_free_.assign(slots_.size(), true);
  pending_tel_.reserve(kEvents);
  recent_tel_.reserve(kRecentTelemetry);
  effective_toml_ = setup_.effective_toml;
  calibration_ = setup_.calibration_path;
  status_.enabled = setup_.params.enabled;
  thread_ = std::thread([this] {
    ::pthread_setname_np(::pthread_self(), "tvp-rec");
    run();
  });
}

Recorder::~Recorder() { stop(); }

void Recorder::stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Recorder::frame(const cv::Mat& grey, const recording::FrameRow& row, const Fix& fix, const cv::Rect& roi) {
  int slot = -1;
  {
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < slot_free_.size(); ++i)
      if (slot_free_[i]) {
        slot = static_cast<int>(i);
        slot_free_[i] = false;
        break;
      }
  }
  if (slot >= 0) grey.copyTo(slots_[static_cast<std::size_t>(slot)]);  // same size: no allocation
  {
    std::lock_guard lock(mutex_);
    if (size_ == ring_.size()) {  // the recorder is stuck: nothing of this frame is recorded
      ++events_dropped_;
      ++status_.frames_dropped;
      if (slot >= 0) slot_free_[static_cast<std::size_t>(slot)] = true;
      return;
    }
    Event& e = ring_[(head_ + size_) % ring_.size()];
    e.kind = Kind::frame;
    e.slot = slot;
    e.row = row;
    e.fix = fix;
    e.roi = roi;
    if (slot >= 0) {
      e.row.unrecorded_before = unrecorded_run_;
      unrecorded_run_ = 0;
    } else {
      ++unrecorded_run_;
      ++status_.frames_dropped;
    }
    ++size_;
  }
  cv_.notify_one();
}

void Recorder::telemetry(const runloop::FedSample& sample) {
  {
    std::lock_guard lock(mutex_);
    if (size_ == ring_.size()) {
      ++events_dropped_;
      return;
    }
    Event& e = ring_[(head_ + size_) % ring_.size()];
    e.kind = Kind::telemetry;
    e.sample = sample;
    ++size_;
  }
  cv_.notify_one();
}

void Recorder::reload(std::string toml, std::string calibration, std::vector<runloop::FedSample> history) {
  {
    std::lock_guard lock(mutex_);
    reload_ = Reload{std::move(toml), std::move(calibration), std::move(history)};
    // The marker keeps its place among the frames: frames before it belong to the old part.
    // With the ring full the reload is taken after the events already queued.
    if (size_ < ring_.size()) {
      ring_[(head_ + size_) % ring_.size()].kind = Kind::reload;
      ++size_;
    }
  }
  cv_.notify_one();
}

void Recorder::utc(std::int64_t t_ns, std::int64_t utc_ns) {
  {
    std::lock_guard lock(mutex_);
    utc_ring_[utc_next_] = Utc{t_ns, utc_ns};
    utc_next_ = (utc_next_ + 1) % utc_ring_.size();
  }
  cv_.notify_all();
}

RecorderStatus Recorder::status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

std::string Recorder::part_config(const std::string& dir) {
  if (calibration_.empty()) return effective_toml_;
  // The calibration is copied beside config.toml and named relative to it, so the part
  // replays on any machine.
  const fs::path src(calibration_);
  const std::string name = "calibration" + src.extension().string();
  fs::copy_file(src, fs::path(dir) / name, fs::copy_options::overwrite_existing);
  toml::table t = toml::parse(effective_toml_);
  if (toml::table* cam = t["camera"].as_table()) cam->insert_or_assign("calibration_file", name);
  std::ostringstream os;
  os << "# tvpd: the configuration of this recording (the calibration file is beside it).\n\n" << t << "\n";
  return os.str();
}

bool Recorder::open_part(const std::string& reason) {
  const std::string& base = setup_.params.directory;
  std::error_code ec;
  fs::create_directories(base, ec);
  if (ec) {
    fail("cannot create " + base + " (" + ec.message() + ")");
    return false;
  }
  const double mb = free_mb(base);
  if (mb >= 0.0 && mb < setup_.params.min_free_mb) {
    stopped_for_space_ = true;
    fail("free space " + std::to_string(static_cast<long long>(mb)) + " MB below min_free_mb " +
         std::to_string(static_cast<long long>(setup_.params.min_free_mb)) + " MB");
    return false;
  }
  try {
    if (session_dir_.empty()) {
      std::string name = session_name();
      fs::path p = fs::path(base) / name;
      for (int k = 2; fs::exists(p); ++k) p = fs::path(base) / (name + "-" + std::to_string(k));
      fs::create_directories(p);
      session_dir_ = p.string();
    }
    char n[16];
    std::snprintf(n, sizeof n, "%03d", next_part_);
    const std::string dir = (fs::path(session_dir_) / n).string();
    fs::create_directories(dir);
    part_ = std::make_unique<PartWriter>(dir, PartWriter::Geometry{setup_.width_px, setup_.height_px, setup_.fps, setup_.format},
                                         part_config(dir));
    ++next_part_;
    // The telemetry the pipeline holds now, first: the part replays on its own.
    std::vector<runloop::FedSample> start = recent_tel_;
    std::sort(start.begin(), start.end(), by_time);
    last_written_att_ns_ = last_written_hgt_ns_ = -1;
    for (const auto& s : start) {
      std::int64_t& last = s.attitude ? last_written_att_ns_ : last_written_hgt_ns_;
      if (t_of(s) <= last) continue;
      part_->telemetry(s);
      last = t_of(s);
    }
  } catch (const std::exception& e) {
    part_.reset();
    fail(std::string("cannot start a part: ") + e.what());
    return false;
  }
  last_frame_t_ns_ = -1;
  {
    std::lock_guard lock(mutex_);
    status_.recording = true;
    status_.problem.clear();
    status_.part = next_part_ - 1;
    status_.parts = static_cast<std::uint64_t>(next_part_);
    status_.session_dir = session_dir_;
    status_.free_mb = mb;
  }
  log(LogLevel::info, "recording part " + part_->dir() + " (" + reason + ")");
  return true;
}

void Recorder::close_part(const std::string& why_stopped) {
  if (!part_) return;
  flush_telemetry(true);
  const std::string dir = part_->dir();
  const int frames = part_->frames();
  try {
    part_->close();
  } catch (const std::exception& e) {
    log(LogLevel::error, "closing " + dir + ": " + e.what());
  }
  part_.reset();
  log(LogLevel::info, "closed " + dir + " (" + std::to_string(frames) + " frames)");
  std::lock_guard lock(mutex_);
  status_.recording = false;
  status_.problem = why_stopped;
}

void Recorder::fail(const std::string& what) {
  bool first = false;
  {
    std::lock_guard lock(mutex_);
    first = status_.problem != what;
  }
  if (part_) {
    try {
      part_->close();
    } catch (...) {
    }
    part_.reset();
  }
  {
    std::lock_guard lock(mutex_);
    status_.recording = false;
    status_.problem = what;
  }
  if (first) log(LogLevel::error, "recording stopped: " + what + " (positioning continues; retrying)");
  retry_at_ns_ = mono_ns() + kRetryAfterFailureNs;
}

void Recorder::flush_telemetry(bool all) {
  if (pending_tel_.empty()) return;
  std::sort(pending_tel_.begin(), pending_tel_.end(), by_time);
  std::size_t n = 0;
  for (; n < pending_tel_.size(); ++n) {
    const runloop::FedSample& s = pending_tel_[n];
    if (!all && t_of(s) > newest_tel_ns_ - kTelemetryReorderNs) break;
    std::int64_t& last = s.attitude ? last_written_att_ns_ : last_written_hgt_ns_;
    if (t_of(s) <= last) continue;  // late or a repeated time stamp: the CSV holds one per time
    if (part_) {
      try {
        part_->telemetry(s);
      } catch (const std::exception& e) {
        fail(std::string("writing telemetry.csv: ") + e.what());
      }
    }
    last = t_of(s);
    if (recent_tel_.size() == kRecentTelemetry) recent_tel_.erase(recent_tel_.begin());
    recent_tel_.push_back(s);
  }
  pending_tel_.erase(pending_tel_.begin(), pending_tel_.begin() + static_cast<std::ptrdiff_t>(n));
}

void Recorder::handle(Event& e) {
  switch (e.kind) {
    case Kind::telemetry:
      pending_tel_.push_back(e.sample);
      newest_tel_ns_ = std::max(newest_tel_ns_, t_of(e.sample));
      return;
    case Kind::reload: {
      std::optional<Reload> r;
      {
        std::lock_guard lock(mutex_);
        r = std::move(reload_);
        reload_.reset();
      }
      if (!r) return;
      close_part("configuration reloaded");
      effective_toml_ = std::move(r->toml);
      calibration_ = std::move(r->calibration);
      recent_tel_.clear();
      pending_tel_.clear();
      // What the new pipeline was given comes first in the new part.
      for (const auto& s : r->history) pending_tel_.push_back(s);
      last_written_att_ns_ = last_written_hgt_ns_ = -1;
      return;
    }
    case Kind::frame: break;
  }
  if (!setup_.params.enabled) return;
  const std::int64_t now = mono_ns();
  if (!part_ && !stopped_for_space_ && now >= retry_at_ns_) open_part(next_part_ == 0 ? "session start" : "resumed");
  if (part_) {
    try {
      if (e.slot >= 0) {
        recording::FrameRow row = e.row;
        {
          // The I/O thread hands the fix to the FC session and then tells us the UTC it
          // was sent with; the processing thread may get the frame to us first. Wait for
          // it (this thread only: no fix waits), at most kUtcWaitNs past processing.
          std::unique_lock lock(mutex_);
          const auto arrived = [&] {
            for (const Utc& u : utc_ring_)
              if (u.t_ns == row.t_ns) return true;
            return false;
          };
          const std::int64_t wait_ns = row.proc_ns.value_or(0) + kUtcWaitNs - mono_ns();
          if (wait_ns > 0)
            cv_.wait_for(lock, std::chrono::nanoseconds(wait_ns), [&] { return stop_ || arrived(); });
          for (const Utc& u : utc_ring_)
            if (u.t_ns == row.t_ns && u.utc_ns != 0) row.utc_ns = u.utc_ns;
        }
        if (row.t_ns > last_frame_t_ns_) {
          flush_telemetry(false);
          part_->frame(slots_[static_cast<std::size_t>(e.slot)], row, e.roi);
          last_frame_t_ns_ = row.t_ns;
          std::lock_guard lock(mutex_);
          ++status_.frames_recorded;
        }
      }
      if (part_) part_->fix(e.fix);
    } catch (const std::exception& ex) {
      fail(ex.what());
    }
  } else {
    std::lock_guard lock(mutex_);
    ++status_.frames_not_recorded;
  }
  if (e.slot >= 0) {
    std::lock_guard lock(mutex_);
    slot_free_[static_cast<std::size_t>(e.slot)] = true;
  }
}

void Recorder::periodic(std::int64_t now_ns) {
  if (!setup_.params.enabled) return;
  const double mb = free_mb(setup_.params.directory);
  {
    std::lock_guard lock(mutex_);
    status_.free_mb = mb;
  }
  if (part_ && mb >= 0.0 && mb < setup_.params.min_free_mb) {
    stopped_for_space_ = true;
    close_part("free space " + std::to_string(static_cast<long long>(mb)) + " MB below min_free_mb");
    log(LogLevel::warning, "recording stopped: free space " + std::to_string(static_cast<long long>(mb)) +
                               " MB below min_free_mb (positioning continues)");
    return;
  }
  if (!part_ && stopped_for_space_ && mb >= kResumeFactor * setup_.params.min_free_mb) {
    stopped_for_space_ = false;
    retry_at_ns_ = now_ns;  // the next frame opens a new part
  }
  if (part_ && static_cast<double>(part_->video_bytes()) >= setup_.params.split_mb * kBytesPerMb) {
    close_part("");
    open_part("split at split_mb");
  }
}

void Recorder::run() {
  std::vector<Event> batch;
  batch.reserve(ring_.size());
  std::int64_t next_check = 0;
  for (;;) {
    bool stop = false;
    {
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_ || size_ > 0; });
      batch.clear();
      for (; size_ > 0; --size_, head_ = (head_ + 1) % ring_.size()) batch.push_back(ring_[head_]);
      stop = stop_;
    }
    for (Event& e : batch) handle(e);
    bool reload_left = false;
    {
      std::lock_guard lock(mutex_);
      reload_left = reload_.has_value();
    }
    if (reload_left) {
      Event marker;
      marker.kind = Kind::reload;
      handle(marker);
    }
    const std::int64_t now = mono_ns();
    if (now >= next_check) {
      periodic(now);
      flush_telemetry(false);
      next_check = now + kCheckPeriodNs;
      checked_at_bytes_ = part_ ? part_->video_bytes() : 0;
    } else if (part_ && static_cast<double>(part_->video_bytes() - std::min(checked_at_bytes_, part_->video_bytes())) >=
                            kCheckReserveShare * setup_.params.min_free_mb * kBytesPerMb) {
      // Written a quarter of the reserve since the last check: check now, so that frames
      // coming faster than the disk has reserve per second never fill it (the CSVs of the
      // part, written last, need the reserve to be there).
      periodic(now);
      checked_at_bytes_ = part_ ? part_->video_bytes() : 0;
    }
    if (stop) break;
  }
  close_part("daemon stopped");
}

}  // namespace tvp::daemon
