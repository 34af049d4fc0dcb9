// Instruction count of the file backend per frame under callgrind: FrameSource::next() on a
// recording read as fast as possible (decoding included; callgrind_annotate --inclusive=yes
// splits it into RecordingReader::next, the decoder, and the rest, the hand-over). Collection
// is toggled around the next() calls after a warm-up frame:
//
//   valgrind --tool=callgrind --collect-atstart=no callgrind_file_source RECORDING [FRAMES]
#include <cstdio>
#include <cstdlib>

#include <valgrind/callgrind.h>

#include "tvp/capture/file.hpp"

int main(int argc, char** argv) {
  using namespace tvp::capture;
  if (argc < 2) {
    std::fprintf(stderr, "usage: callgrind_file_source RECORDING [FRAMES]\n");
    return 2;
  }
  const int frames = argc > 2 ? std::atoi(argv[2]) : 5;
  CaptureParams p;
  p.source = SourceKind::file;
  p.device = argv[1];
  p.file_pace = FilePace::fast;
  auto source = file::open(p, Logger([](auto, auto, auto) {}));
  Frame f;
  if (source->next(f, std::chrono::seconds(10)) != Status::ok) return 1;  // warm-up: buffers allocated
  int n = 0;
  for (; n < frames; ++n) {
    CALLGRIND_TOGGLE_COLLECT;
    const Status s = source->next(f, std::chrono::seconds(10));
    CALLGRIND_TOGGLE_COLLECT;
    if (s != Status::ok) break;
  }
  std::printf("%d frames %dx%d through FrameSource::next()\n", n, source->info().width_px, source->info().height_px);
  return n == frames ? 0 : 1;
}
