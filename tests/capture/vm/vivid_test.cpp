// The V4L2 backend against a real driver: the kernel's vivid, inside a QEMU guest
// (run-vm-test.sh boots it; ../shared/tools/vivid-vm). No OpenCV and no GoogleTest, so the
// guest carries only libc/libstdc++ and boots in seconds. Prints one line per check and
// exits 0 only when every check passed.
//
//   vivid_test [/dev/video0]
//
// What it checks (issue 11): GREY, YUYV and NV12 at 1280x720 and 1920x1080 (plus UYVY and
// NV16 at 720p): frames of the right size with strictly increasing timestamps; the luma of
// vivid's test pattern agrees across formats; stream off/on and close/reopen; the threaded
// source under a slow consumer (newest wins, drops counted); vivid's "Disconnect" control
// (the node vanishes like an unplugged camera) and a 100 % frame-drop stall each lead to one
// loss and a reopen once frames flow again; requests the device does not offer name what it
// offers. It also prints the per-frame cost from dequeue to luma view and the capture-to-
// consumer hand-off latency measured in the guest.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include "../capture_error.hpp"
#include "tvp/capture/v4l2.hpp"

using namespace tvp::capture;
using namespace std::chrono_literals;

namespace {

int g_failures = 0;
int g_checks = 0;

void check(bool ok, const std::string& what) {
  ++g_checks;
  if (!ok) ++g_failures;
  std::printf("%s: %s\n", ok ? "PASS" : "FAIL", what.c_str());
}

/// Log lines of the capture library, printed and kept for counting.
struct LogRecorder {
  std::mutex m;
  std::vector<std::string> lines;
  Logger logger() {
    return Logger(
        [this](LogLevel level, std::string_view cat, std::string_view msg) {
          const std::lock_guard lock(m);
          lines.emplace_back(msg);
          std::printf("  log %.*s %s: %.*s\n", static_cast<int>(cat.size()), cat.data(), to_string(level),
                      static_cast<int>(msg.size()), msg.data());
        },
        LogLevel::info);
  }
  int count(const std::string& needle) {
    const std::lock_guard lock(m);
    return static_cast<int>(
        std::count_if(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(needle) != std::string::npos; }));
  }
  void clear() {
    const std::lock_guard lock(m);
    lines.clear();
  }
};

/// Sets a vivid control by its exact name through a separate file descriptor, closed at
/// once: vivid re-registers a disconnected node only when its last user has closed it.
bool set_vivid_control(const std::string& path, const std::string& name, std::int64_t value) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK);
  if (fd < 0) return false;
  bool done = false;
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (::ioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    if (name == q.name) {
      v4l2_control c{};
      c.id = q.id;
      c.value = static_cast<std::int32_t>(value);
      done = ::ioctl(fd, VIDIOC_S_CTRL, &c) == 0;
      if (!done) std::printf("  S_CTRL %s: %s\n", q.name, std::strerror(errno));
      break;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  ::close(fd);
  return done;
}

/// Mean luma of a 16 × 9 grid of blocks: vivid's colour bars, comparable across formats.
struct Signature {
  static constexpr int kCols = 16, kRows = 9;
  double block[kRows][kCols] = {};
};
Signature signature(const LumaView& v) {
  Signature s;
  for (int br = 0; br < Signature::kRows; ++br)
    for (int bc = 0; bc < Signature::kCols; ++bc) {
      // The central half of each block: bar edges (which move with the chroma siting) excluded.
      const int r0 = v.height_px * (4 * br + 1) / (4 * Signature::kRows), r1 = v.height_px * (4 * br + 3) / (4 * Signature::kRows);
      const int c0 = v.width_px * (4 * bc + 1) / (4 * Signature::kCols), c1 = v.width_px * (4 * bc + 3) / (4 * Signature::kCols);
      double sum = 0;
      for (int r = r0; r < r1; ++r)
        for (int c = c0; c < c1; ++c) sum += v.row(r)[c];
      s.block[br][bc] = sum / ((r1 - r0) * (c1 - c0));
    }
  return s;
}
double max_difference(const Signature& a, const Signature& b) {
  double d = 0;
  for (int r = 0; r < Signature::kRows; ++r)
    for (int c = 0; c < Signature::kCols; ++c) d = std::max(d, std::abs(a.block[r][c] - b.block[r][c]));
  return d;
}
double contrast(const Signature& s) {
  double lo = 255, hi = 0;
  for (const auto& row : s.block)
    for (double b : row) lo = std::min(lo, b), hi = std::max(hi, b);
  return hi - lo;
}

CaptureParams params_for(const std::string& path, PixelFormat f, int w, int h) {
  CaptureParams p;
  p.device = path;
  p.pixel_format = f;
  p.width_px = w;
  p.height_px = h;
  // vivid's webcam input: 12.5 Hz at 720p, 5 Hz at 1080p.
  p.fps = h >= 1080 ? 5.0 : 12.5;
  p.stall_timeout_ms = h >= 1080 ? 2000 : 1000;
  return p;
}

struct Grab {
  int frames = 0;
  bool sizes_ok = true, increasing = true, clock_ok = true;
  std::int64_t first_t = 0, last_t = 0;
  std::vector<std::int64_t> cost_ns;  // dequeue → luma view
  Signature sig;
};

/// Dequeues n frames from an open device, releasing each, checking size and timestamps.
Grab grab(v4l2::V4l2Device& dev, int n, std::int64_t after_t_ns, int w, int h) {
  Grab g;
  const auto interval_ns = static_cast<std::int64_t>(1e9 / dev.info().fps);
  std::int64_t prev = after_t_ns;
  for (int tries = 0; g.frames < n && tries < 4 * n; ++tries) {
    FrameData f;
    const int r = dev.dequeue(f, 3s);
    if (r == -EAGAIN) continue;
    if (r != 0) {
      std::printf("  dequeue: %s\n", std::strerror(-r));
      break;
    }
    g.cost_ns.push_back(monotonic_now_ns() - f.dequeue_ns);
    if (f.luma.width_px != w || f.luma.height_px != h) g.sizes_ok = false;
    if (f.t_ns <= prev) g.increasing = false;
    if (g.frames == 0) g.first_t = f.t_ns;
    // On our clock: within two frame intervals of the dequeue. (vivid stamps a frame with the
    // end of the period it is delivered in, up to one interval after the dequeue.)
    if (std::llabs(f.dequeue_ns - f.t_ns) > 2 * interval_ns) g.clock_ok = false;
    prev = g.last_t = f.t_ns;
    if (g.frames == n - 1) g.sig = signature(f.luma);
    dev.release(f.slot);
    ++g.frames;
  }
  return g;
}

std::string us(std::int64_t ns) { return std::to_string(ns / 1000) + "." + std::to_string(ns % 1000 / 100) + " µs"; }

std::string median_max(std::vector<std::int64_t> v) {
  if (v.empty()) return "n/a";
  std::sort(v.begin(), v.end());
  return "median " + us(v[v.size() / 2]) + ", max " + us(v.back()) + " (" + std::to_string(v.size()) + " frames)";
}

std::string open_error(const CaptureParams& p) {
  return testing::capture_error_of([&] { v4l2::open(p, Logger([](auto, auto, auto) {})); });
}

/// Three frames from a freshly opened source: it streams.
bool warm_up(FrameSource& source) {
  Frame f;
  int n = 0;
  while (n < 3 && source.next(f, 3s) == Status::ok) ++n;
  return n == 3;
}

struct Outage {
  int lost = 0;   // device_lost statuses seen
  int after = 0;  // frames after the loss (3 = recovered)
  SourceStats stats;
};
/// Consumes the source through a fault: cure() is called once, cure_after the start, and
/// the loop ends at the third frame after the loss (or after 20 s more).
template <typename Cure>
Outage ride_out(FrameSource& source, std::chrono::seconds cure_after, Cure cure) {
  Outage o;
  Frame f;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + cure_after + 20s;
  bool cured = cure_after.count() == 0;
  while (o.after < 3 && std::chrono::steady_clock::now() < deadline) {
    if (!cured && std::chrono::steady_clock::now() >= start + cure_after) cured = cure();
    const Status s = source.next(f, 500ms);
    if (s == Status::device_lost) ++o.lost;
    if (s == Status::ok && o.lost > 0 && cured) ++o.after;
  }
  f.release();
  o.stats = source.stats();
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const std::string path = argc > 1 ? argv[1] : "/dev/video0";
  const auto t_start = std::chrono::steady_clock::now();
  LogRecorder rec;

  // ------------------------------------------------------------------ what vivid offers
  v4l2::NodeReport report;
  try {
    report = v4l2::describe(path);
  } catch (const CaptureError& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  std::printf("node %s: %s, %s, %s; current %s\n", path.c_str(), report.driver.c_str(), report.card.c_str(),
              report.bus_info.c_str(), report.current.c_str());
  std::printf("offers: %s\n", v4l2::offer_summary(report).c_str());
  for (const auto& c : report.controls) std::printf("control: %s (%s)\n", c.name.c_str(), c.type.c_str());
  check(report.video_capture, "vivid is a streaming video capture node");
  // The frame counter and clock printed over the pattern change every frame.
  check(set_vivid_control(path, "OSD Text Mode", 2), "OSD text off (pattern is static)");
  // vivid draws GREY with Rec. 709 weights in full range, Y'CbCr formats by default with
  // ITU-R 601 weights in limited range: the same bars are 0–190 DN in one and 16–180 in the
  // other. Ask its pattern generator for 709 full range everywhere, so that equal luma means
  // our extraction is right (the encoding each format reports is in the "opened" log line).
  check(set_vivid_control(path, "Y'CbCr Encoding", 2) && set_vivid_control(path, "Quantization", 1),
        "vivid pattern in Rec. 709, full range");

  // ------------------------------------------ formats × sizes, stream off/on, reopen
  struct Case {
    PixelFormat f;
    int w, h;
  };
  const Case cases[] = {{PixelFormat::grey, 1280, 720}, {PixelFormat::yuyv, 1280, 720}, {PixelFormat::nv12, 1280, 720},
                        {PixelFormat::uyvy, 1280, 720}, {PixelFormat::nv16, 1280, 720}, {PixelFormat::grey, 1920, 1080},
                        {PixelFormat::yuyv, 1920, 1080}, {PixelFormat::nv12, 1920, 1080}};
  Signature ref720, ref1080;
  for (const Case& c : cases) {
    const std::string name = std::string(to_string(c.f)) + " " + std::to_string(c.w) + "x" + std::to_string(c.h);
    CaptureParams p = params_for(path, c.f, c.w, c.h);
    auto dev = v4l2::make_device(p, rec.logger());
    std::string error;
    const int r = dev->open(error);
    check(r == 0, name + ": opens" + (r ? " (" + error + ")" : ""));
    if (r != 0) continue;
    check(std::abs(dev->info().fps - p.fps) < 0.01, name + ": rate " + std::to_string(dev->info().fps) + " Hz");
    const int n = c.h >= 1080 ? 4 : 6;
    const Grab g = grab(*dev, n, 0, c.w, c.h);
    check(g.frames == n, name + ": " + std::to_string(g.frames) + "/" + std::to_string(n) + " frames");
    check(g.sizes_ok, name + ": every frame " + std::to_string(c.w) + "x" + std::to_string(c.h));
    check(g.increasing, name + ": timestamps strictly increasing");
    check(g.clock_ok, name + ": timestamps on CLOCK_MONOTONIC (within two frames of the dequeue)");
    if (g.frames > 1) {
      const double fps = (g.frames - 1) * 1e9 / static_cast<double>(g.last_t - g.first_t);
      std::printf("  %s: %.2f Hz from timestamps; dequeue → luma view %s\n", name.c_str(), fps,
                  median_max(g.cost_ns).c_str());
    }
    check(contrast(g.sig) > 100, name + ": luma shows the colour bars (contrast " + std::to_string(contrast(g.sig)) + " DN)");
    Signature& ref = c.h >= 1080 ? ref1080 : ref720;
    if (c.f == PixelFormat::grey) {
      ref = g.sig;
    } else {
      const double d = max_difference(g.sig, ref);
      check(d <= 3.0, name + ": luma agrees with GREY within " + std::to_string(d) + " DN (bar 3)");
    }
    // Stream off and on without closing: frames continue, later in time.
    error.clear();
    check(dev->restart_stream(error) == 0, name + ": stream off/on" + (error.empty() ? "" : " (" + error + ")"));
    const Grab g2 = grab(*dev, 3, g.last_t, c.w, c.h);
    check(g2.frames == 3 && g2.increasing, name + ": frames after stream off/on, later than before");
    // Close and open again (the reopen path after a loss).
    dev->close();
    check(dev->open(error) == 0, name + ": reopens after close" + (error.empty() ? "" : " (" + error + ")"));
    const Grab g3 = grab(*dev, 3, g2.last_t, c.w, c.h);
    check(g3.frames == 3 && g3.increasing, name + ": frames after reopen, later than before");
    dev->close();
  }

  // ------------------------------------------------------- requests vivid does not offer
  {
    CaptureParams p = params_for(path, PixelFormat::yuyv, 1000, 700);
    const std::string e = open_error(p);
    std::printf("  error: %s\n", e.c_str());
    check(e.find("YUYV 1000x700 not offered by " + path) != std::string::npos && e.find("it offers ") != std::string::npos &&
              e.find("GREY") != std::string::npos && e.find("1280x720 @12.5") != std::string::npos,
          "an unoffered size names what the device offers");
    p = params_for(path, PixelFormat::grey, 1920, 1080);
    p.fps = 30;
    const std::string e2 = open_error(p);
    std::printf("  error: %s\n", e2.c_str());
    check(e2.find("@30 Hz not offered") != std::string::npos && e2.find("at that size it offers @5") != std::string::npos,
          "an unoffered rate names the rates at that size");
    p = params_for(path, PixelFormat::grey, 1280, 720);
    p.exposure_us = 10000;
    const std::string e3 = open_error(p);
    std::printf("  error: %s\n", e3.c_str());
    check(e3.rfind("exposure_us: ", 0) == 0 && e3.find("has no exposure-time control") != std::string::npos,
          "a fixed exposure on a device without exposure control names the key");
  }

  // ------------------------------- a stable link (what /dev/v4l/by-id/… is) as the device
  {
    // The guest has no udev, so no by-id links: make one the way udev does, a symlink.
    const std::string link = "/tmp/usb-vivid-video-index0";
    ::unlink(link.c_str());
    const bool made = ::symlink(path.c_str(), link.c_str()) == 0;
    auto dev = v4l2::make_device(params_for(link, PixelFormat::grey, 1280, 720), rec.logger());
    std::string error;
    const bool opened = made && dev->open(error) == 0;
    const Grab g = opened ? grab(*dev, 3, 0, 1280, 720) : Grab{};
    check(g.frames == 3 && dev->info().device == link, "opens by a symlink (as by /dev/v4l/by-id/…)" +
                                                           (error.empty() ? "" : " (" + error + ")"));
    dev->close();
    ::unlink(link.c_str());
  }

  // ----------------------------------------------------------------- gain set, read back
  {
    CaptureParams p = params_for(path, PixelFormat::grey, 1280, 720);
    p.gain = 50;
    auto dev = v4l2::make_device(p, rec.logger());
    std::string error;
    const bool opened = dev->open(error) == 0;
    check(opened && dev->info().gain == 50.0 && !dev->info().gain_auto,
          "fixed gain 50 set and read back as " + std::to_string(dev->info().gain));
    dev->close();
  }

  // ------------------------------------- vivid stamping the start of exposure (SOE flag)
  {
    rec.clear();
    check(set_vivid_control(path, "Timestamp Source", 1), "vivid stamps the start of exposure");
    auto dev = v4l2::make_device(params_for(path, PixelFormat::grey, 1280, 720), rec.logger());
    std::string error;
    const bool opened = dev->open(error) == 0;
    const Grab g = opened ? grab(*dev, 3, 0, 1280, 720) : Grab{};
    check(g.frames == 3 && g.increasing && rec.count("CLOCK_MONOTONIC at start of exposure") == 1,
          "V4L2_BUF_FLAG_TSTAMP_SRC_SOE read from the buffers");
    dev->close();
    set_vivid_control(path, "Timestamp Source", 0);
  }

  // ------------------------------------------ threaded source: slow consumer, hand-off
  for (const PixelFormat hf : {PixelFormat::grey, PixelFormat::yuyv}) {  // a consumer that waits
    auto source = v4l2::open(params_for(path, hf, 1280, 720), rec.logger());
    Frame f;
    std::vector<std::int64_t> handoff_ns;
    for (int i = 0; i < 12; ++i) {
      if (source->next(f, 3s) != Status::ok) break;
      handoff_ns.push_back(monotonic_now_ns() - f.dequeue_ns());
    }
    const std::string fname(to_string(hf));
    check(handoff_ns.size() == 12, "threaded source delivers " + fname + " frames");
    std::printf("  capture-to-consumer hand-off, DQBUF → next() returns (%s 720p%s): %s\n", fname.c_str(),
                hf == PixelFormat::yuyv ? ", with the luma extraction" : "", median_max(handoff_ns).c_str());
  }
  {
    CaptureParams p = params_for(path, PixelFormat::yuyv, 1280, 720);
    auto source = v4l2::open(p, rec.logger());
    Frame f;
    std::uint64_t dropped = 0;
    std::int64_t prev_seq = -1;
    bool in_order = true;
    for (int i = 0; i < 6; ++i) {  // a consumer slower than the camera (250 ms vs 80 ms)
      if (source->next(f, 3s) != Status::ok) break;
      if (static_cast<std::int64_t>(f.sequence()) <= prev_seq) in_order = false;
      prev_seq = f.sequence();
      if (i > 0) dropped += f.dropped_before();
      std::this_thread::sleep_for(250ms);
    }
    f.release();
    const SourceStats st = source->stats();
    check(in_order && dropped > 0, "slow consumer gets the newest frames, " + std::to_string(dropped) + " dropped");
    check(st.frames_captured >= st.frames_delivered + st.dropped_handoff, "drop accounting adds up");
    std::printf("  capture thread work per frame (YUYV 720p): %s mean over %llu frames\n",
                us(st.capture_work_ns / static_cast<std::int64_t>(std::max<std::uint64_t>(1, st.frames_captured))).c_str(),
                static_cast<unsigned long long>(st.frames_captured));
  }

  // ---------------------- vivid "Disconnect" (an unplugged camera) and a 4-s total stall
  {
    rec.clear();
    auto source = v4l2::open(params_for(path, PixelFormat::grey, 1280, 720), rec.logger());
    check(warm_up(*source) && set_vivid_control(path, "Disconnect", 0), "vivid Disconnect pressed");
    const Outage o = ride_out(*source, 0s, [] { return true; });
    check(o.lost == 1, "disconnect reported once as device_lost (" + std::to_string(o.lost) + ")");
    check(o.after == 3, "frames again after the node came back");
    check(o.stats.losses == 1 && o.stats.reopens == 1, "one loss, one reopen");
    check(rec.count("lost (") == 1 && rec.count("recovered after") == 1, "loss and recovery logged once each");
  }
  {
    rec.clear();
    auto source = v4l2::open(params_for(path, PixelFormat::nv12, 1280, 720), rec.logger());
    check(warm_up(*source) && set_vivid_control(path, "Percentage of Dropped Buffers", 100), "vivid drops every buffer");
    const Outage o = ride_out(*source, 4s, [&] { return set_vivid_control(path, "Percentage of Dropped Buffers", 0); });
    check(o.lost == 1, "a 4 s stall (1 s timeout, several reopens) is one device_lost (" + std::to_string(o.lost) + ")");
    check(o.after == 3, "frames again once vivid delivers");
    check(rec.count("lost (stalled") == 1 && rec.count("recovered after") == 1, "stall and recovery logged once each");
  }

  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  std::printf("VIVID_TEST %s: %d/%d checks passed in %.1f s\n", g_failures ? "FAIL" : "PASS", g_checks - g_failures,
              g_checks, secs);
  return g_failures ? 1 : 0;
}
