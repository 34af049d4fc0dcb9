// libFuzzer target: arbitrary bytes into link::NmeaReader and parse_gga on every sentence.
#include <cstddef>
#include <cstdint>

#include "tvp/link/nmea.hpp"

namespace {
struct Sink : tvp::link::NmeaReader::Sink {
  double acc = 0;
  void on_sentence(const tvp::link::NmeaSentence& s) override {
    if (s.n_fields == 0 || s.n_fields > tvp::link::NmeaSentence::kMaxFields) __builtin_trap();
    for (std::size_t i = 0; i < s.n_fields; ++i) acc += static_cast<double>(s.fields[i].size());
    acc += static_cast<double>(s.talker().size() + s.type().size());
    if (const auto g = tvp::link::parse_gga(s)) {
      if (g->has_position && !(g->lat_deg >= -100.0 && g->lat_deg <= 100.0)) __builtin_trap();
      acc += g->lat_deg + g->lon_deg + g->alt_msl_m + g->hdop + g->utc_seconds_of_day;
    }
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 97;
  tvp::link::NmeaReader reader;
  Sink sink;
  for (std::size_t pos = 1; pos < size; pos += chunk) {
    const std::size_t n = size - pos < chunk ? size - pos : chunk;
    reader.feed(data + pos, n, sink);
  }
  return 0;
}
