// Writes the fuzzers' seed corpora from our own encoders: one file per input, each starting
// with the chunk-size byte the fuzz targets consume first.
// usage: tvp_link_fuzz_seeds MAVLINK_DIR NMEA_DIR
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tvp/link/mavlink.hpp"
#include "tvp/link/nmea.hpp"

namespace {

void write(const std::filesystem::path& p, std::uint8_t chunk, const std::vector<std::uint8_t>& bytes) {
  std::ofstream f(p, std::ios::binary);
  f.put(static_cast<char>(chunk));
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MAVLINK_DIR NMEA_DIR\n", argv[0]);
    return 2;
  }
  const std::filesystem::path mav_dir = argv[1], nmea_dir = argv[2];
  std::filesystem::create_directories(mav_dir);
  std::filesystem::create_directories(nmea_dir);

  tvp::link::FcEmulator fc;
  std::array<std::uint8_t, tvp::link::kMavlinkMaxFrameBytes> buf{};
  std::vector<std::uint8_t> all;
  int n = 0;
  auto frame = [&](std::size_t len) {
    std::vector<std::uint8_t> one(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(len));
    write(mav_dir / ("frame" + std::to_string(n++)), 63, one);
    all.insert(all.end(), one.begin(), one.end());
  };
  for (bool v1 : {false, true}) {
    fc.set_mavlink1(v1);
    frame(fc.heartbeat(3, buf));
    frame(fc.attitude(1234, 0.1, -0.2, 3.0, buf));
    frame(fc.global_position_int(1240, 47.4, 8.5, 560, 40.5, buf));
    frame(fc.system_time(1'700'000'000'000'000ULL, 1250, buf));
    frame(fc.timesync(0, 99, buf));
    frame(fc.timesync(123'456'789, 99, buf));
    frame(fc.scaled_pressure(1260, 1013.25, 21.5, buf));
  }
  fc.set_mavlink1(false);
  frame(fc.attitude_quaternion(1270, {1, 0, 0, 0}, buf));
  frame(fc.altitude(1'280'000, 39.5, buf));
  write(mav_dir / "stream", 7, all);

  tvp::link::NmeaEncoder enc(tvp::link::NmeaConfig{});
  tvp::Fix f;
  f.valid = true;
  f.lat_deg = -33.8567844;
  f.lon_deg = 151.2152967;
  f.alt_m = 60;
  f.sigma_h_m = 0.4;
  f.yaw_valid = true;
  f.yaw_rad = 2.0;
  for (int k = 0; k < 3; ++k) {
    f.t_ns = k * 100'000'000;
    f.uav_ned_m = Eigen::Vector3d(0.1 * k, 0, -20);
    f.valid = k != 2;
    const std::string_view e = enc.encode(f, 1'797'154'215'000'000'000 + k * 100'000'000LL);
    write(nmea_dir / ("epoch" + std::to_string(k)), 96, std::vector<std::uint8_t>(e.begin(), e.end()));
  }
  // Empty time and date fields, as other receivers (and tvp before issue 8) send them.
  {
    const std::string body = "GPGGA,,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,";
    char cs[8];
    std::snprintf(cs, sizeof cs, "*%02X\r\n", tvp::link::nmea_checksum(body));
    const std::string line = "$" + body + cs;
    write(nmea_dir / "empty_time", 96, std::vector<std::uint8_t>(line.begin(), line.end()));
  }
  return 0;
}
