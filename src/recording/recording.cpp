#include "tvp/recording/recording.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace tvp::recording {

namespace fs = std::filesystem;

namespace {

std::string join(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

// video.mkv first, then regions.tvpr, then frames/, then any other video.<ext> (a
// recording made by other equipment, e.g. video.mp4).
std::string find_video(const std::string& dir) {
  const std::string mkv = join(dir, RecordingLayout::video_mkv);
  const std::string regions = join(dir, RecordingLayout::regions_file);
  if (fs::is_regular_file(mkv) && fs::exists(regions))
    throw CsvError(dir + ": holds both video.mkv and regions.tvpr; keep the one the frames.csv belongs to");
  if (fs::is_regular_file(mkv)) return mkv;
  if (fs::is_regular_file(regions)) return regions;
  const std::string seq = join(dir, RecordingLayout::frames_dir);
  if (fs::is_directory(seq)) return seq;
  std::vector<std::string> others;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().stem() == "video") others.push_back(e.path().string());
  std::sort(others.begin(), others.end());
  if (others.size() == 1) return others.front();
  if (others.size() > 1)
    throw CsvError(dir + ": several video.* files (" + others[0] + ", " + others[1] +
                   "...); keep one, or name the one to use video.mkv");
  throw CsvError(dir + ": recording has no video.mkv, video.<ext> or frames/ directory");
}

std::string prepare_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw CsvError(dir + ": cannot create recording directory (" + ec.message() + ")");
  if (fs::exists(join(dir, RecordingLayout::frames_csv)))
    throw CsvError(dir + ": already holds a recording (frames.csv exists); choose an empty directory");
  // Frames of another recording (without its frames.csv) are never overwritten either.
  for (const char* name : {RecordingLayout::video_mkv, RecordingLayout::regions_file, RecordingLayout::frames_dir})
    if (fs::exists(join(dir, name)))
      throw CsvError(dir + ": already holds " + name + "; choose an empty directory");
  return dir;
}

std::vector<std::string> frames_columns(const RecordingWriterOptions& o) {
  std::vector<std::string> c{"index", "t_ns"};
  if (o.utc_column) c.emplace_back("utc_ns");
  if (o.daemon_columns) c.insert(c.end(), {"sequence", "proc_ns", "unrecorded_before"});
  return c;
}

}  // namespace

RecordingReader::RecordingReader(const std::string& dir, const FrameReadOptions& read_options) : dir_(dir) {
  if (!fs::is_directory(dir)) throw CsvError(dir + ": recording directory does not exist");
  frames_csv_path_ = join(dir, RecordingLayout::frames_csv);
  frames_ = read_frames_csv(frames_csv_path_);
  telemetry_ = read_telemetry_csv(join(dir, RecordingLayout::telemetry_csv));
  const std::string cfg = join(dir, RecordingLayout::config_toml);
  if (fs::is_regular_file(cfg)) config_path_ = cfg;
  video_path_ = find_video(dir);
  source_ = FrameSource::open(video_path_, read_options);
  const int hint = source_->frame_count_hint();
  if (hint >= 0 && static_cast<std::size_t>(hint) != frames_.size())
    throw CsvError(video_path_ + ": " + std::to_string(hint) + " images, but " + frames_csv_path_ + " has " +
                   std::to_string(frames_.size()) + " rows");
}

std::optional<std::vector<TruthRow>> RecordingReader::read_truth() const {
  const std::string p = join(dir_, RecordingLayout::truth_csv);
  if (!fs::exists(p)) return std::nullopt;
  return read_truth_csv(p);
}

std::optional<std::vector<Fix>> RecordingReader::read_fixes() const {
  const std::string p = join(dir_, RecordingLayout::fixes_csv);
  if (!fs::exists(p)) return std::nullopt;
  return read_fixes_csv(p);
}

bool RecordingReader::next(cv::Mat& grey, FrameRow& row) {
  if (finished_) return false;
  if (next_row_ == frames_.size()) {
    finished_ = true;
    // Every row delivered: the video must be exhausted too, else frames and rows are
    // misaligned somewhere and every timestamp would be suspect.
    if (source_->read(extra_))
      throw CsvError(video_path_ + ": holds more frames than the " + std::to_string(frames_.size()) + " rows of " +
                     frames_csv_path_);
    return false;
  }
  if (!source_->read(grey))
    throw CsvError(video_path_ + ": truncated or unreadable after " + std::to_string(source_->frames_read()) +
                   " frames; " + frames_csv_path_ + " has " + std::to_string(frames_.size()) + " rows");
  row = frames_[next_row_++];
  return true;
}

RecordingWriter::RecordingWriter(const std::string& dir, const RecordingWriterOptions& options)
    : dir_(prepare_dir(dir)),
      mode_(options.format),
      sink_(FrameSink::open(options.format, join(dir, frames_file_name(options.format)), options.width_px,
                            options.height_px, options.fps, options.encoder)),
      frames_csv_(join(dir, RecordingLayout::frames_csv), frames_columns(options)),
      telemetry_(join(dir, RecordingLayout::telemetry_csv), options.daemon_columns),
      utc_column_(options.utc_column),
      daemon_columns_(options.daemon_columns) {}

void RecordingWriter::write_frame(const cv::Mat& grey, std::int64_t t_ns, std::optional<std::int64_t> utc_ns) {
  write_frame(grey, t_ns, cv::Rect(), utc_ns);
}

void RecordingWriter::write_frame(const cv::Mat& grey, std::int64_t t_ns, const cv::Rect& search_region,
                                  std::optional<std::int64_t> utc_ns) {
  FrameRow row;
  row.t_ns = t_ns;
  row.utc_ns = utc_ns;
  write_frame(grey, row, search_region);
}

void RecordingWriter::write_frame(const cv::Mat& grey, const FrameRow& row, const cv::Rect& search_region) {
  if (index_ > 0 && row.t_ns <= last_t_ns_)
    throw CsvError(frames_csv_.path() + ": frame " + std::to_string(index_) + " t_ns " + std::to_string(row.t_ns) +
                   " not after the previous frame's " + std::to_string(last_t_ns_));
  sink_->write(grey, search_region);
  frames_csv_.integer(index_).integer(row.t_ns);
  auto opt = [this](const std::optional<std::int64_t>& v) { v ? frames_csv_.integer(*v) : frames_csv_.empty(); };
  if (utc_column_) opt(row.utc_ns);
  if (daemon_columns_) {
    opt(row.sequence);
    opt(row.proc_ns);
    opt(row.unrecorded_before);
  }
  frames_csv_.end_row();
  ++index_;
  last_t_ns_ = row.t_ns;
}

void RecordingWriter::write_config(const std::string& toml_text) {
  const std::string p = join(dir_, RecordingLayout::config_toml);
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << toml_text;
  out.close();
  if (!out) throw CsvError(p + ": cannot write");
}

void RecordingWriter::close() {
  sink_->close();
  frames_csv_.close();
  telemetry_.close();
}

}  // namespace tvp::recording
