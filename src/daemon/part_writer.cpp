#include "part_writer.hpp"

#include <filesystem>
#include <system_error>

namespace tvp::daemon {

namespace fs = std::filesystem;

PartWriter::PartWriter(const std::string& dir, const Geometry& g, const std::string& config_toml) : dir_(dir) {
  recording::RecordingWriterOptions o;
  o.format = g.format.mode;
  o.encoder = g.format.encoder_options();
  o.width_px = g.width_px;
  o.height_px = g.height_px;
  o.fps = g.fps;
  o.utc_column = true;
  o.daemon_columns = true;
  writer_ = std::make_unique<recording::RecordingWriter>(dir, o);
  writer_->write_config(config_toml);
  fixes_ = std::make_unique<recording::FixesCsvWriter>((fs::path(dir) / recording::RecordingLayout::fixes_csv).string());
}

PartWriter::~PartWriter() {
  if (closed_) return;
  try {
    close();
  } catch (...) {  // a failing disk: what could be written is there
  }
}

void PartWriter::frame(const cv::Mat& grey, const recording::FrameRow& row, const cv::Rect& search_region) {
  writer_->write_frame(grey, row, search_region);
}

void PartWriter::telemetry(const runloop::FedSample& s) {
  if (s.attitude)
    writer_->telemetry().write(s.att.t_ns, &s.att, nullptr, s.rx_ns);
  else
    writer_->telemetry().write(s.hgt.t_ns, nullptr, &s.hgt, s.rx_ns);
}

void PartWriter::fix(const Fix& f) { fixes_->write(f); }

std::uint64_t PartWriter::video_bytes() const {
  std::error_code ec;
  const auto n = fs::file_size(fs::path(dir_) / recording::frames_file_name(writer_->mode()), ec);
  return ec ? 0 : n;
}

void PartWriter::close() {
  closed_ = true;
  fixes_->close();
  writer_->close();
}

}  // namespace tvp::daemon
