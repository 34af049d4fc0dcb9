// Per-frame cost of the V4L2 backend from dequeue to luma view, against vivid in the QEMU
// guest (callgrind-in-vm.sh runs it under callgrind there: instruction counts are the stable
// measure, the guest's clock is emulated). No OpenCV.
//
//   vivid_bench FOURCC WIDTHxHEIGHT FRAMES [/dev/video0]
//
// Prints the wall time of each dequeue() → view (poll wake-up excluded: measured from the
// moment DQBUF returned) and exits 0 when every frame arrived with the right size.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "tvp/capture/v4l2.hpp"

using namespace tvp::capture;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: vivid_bench GREY|NV12|YUYV|… WIDTHxHEIGHT FRAMES [/dev/video0]\n");
    return 2;
  }
  std::string name = argv[1];
  for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto format = pixel_format_from_string(name);
  int w = 0, h = 0;
  if (!format || std::sscanf(argv[2], "%dx%d", &w, &h) != 2) {
    std::fprintf(stderr, "vivid_bench: bad format or size\n");
    return 2;
  }
  const int frames = std::atoi(argv[3]);
  CaptureParams p;
  p.device = argc > 4 ? argv[4] : "/dev/video0";
  p.pixel_format = *format;
  p.width_px = w;
  p.height_px = h;
  p.fps = 0;  // whatever vivid runs at this size
  p.stall_timeout_ms = 10000;
  auto dev = v4l2::make_device(p, Logger([](auto, auto, auto) {}));
  std::string error;
  if (dev->open(error) != 0) {
    std::fprintf(stderr, "vivid_bench: %s\n", error.c_str());
    return 1;
  }
  std::vector<std::int64_t> cost;
  int bad = 0;
  while (static_cast<int>(cost.size()) < frames) {
    FrameData f;
    const int r = dev->dequeue(f, std::chrono::seconds(20));
    if (r == -EAGAIN) continue;
    if (r != 0) {
      std::fprintf(stderr, "vivid_bench: dequeue: %s\n", std::strerror(-r));
      return 1;
    }
    cost.push_back(monotonic_now_ns() - f.dequeue_ns);
    if (f.luma.width_px != w || f.luma.height_px != h) ++bad;
    dev->release(f.slot);
  }
  dev->close();
  std::sort(cost.begin(), cost.end());
  std::printf("BENCH %s %dx%d: %d frames, dequeue → luma view wall median %.1f µs, min %.1f µs%s\n", argv[1], w, h,
              frames, static_cast<double>(cost[cost.size() / 2]) / 1e3, static_cast<double>(cost.front()) / 1e3,
              bad ? " (WRONG SIZE)" : "");
  return bad ? 1 : 0;
}
