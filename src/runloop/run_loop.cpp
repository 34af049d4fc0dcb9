#include "tvp/runloop/run_loop.hpp"

#include <algorithm>
#include <cmath>

#include "tvp/recording/files.hpp"

namespace tvp::runloop {

namespace {
std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }
}  // namespace

LoopParams loop_params(const config::Config& cfg) {
  LoopParams p;
  p.latency_ns = ms_to_ns(cfg.telemetry.latency_ms);
  p.max_gap_ns = ms_to_ns(cfg.telemetry.max_gap_ms);
  p.wait_ns = ms_to_ns(cfg.daemon.telemetry_wait_ms);
  return p;
}

const char* to_string(Release r) noexcept {
  switch (r) {
    case Release::wait: return "wait";
    case Release::covered: return "covered";
    case Release::deadline: return "deadline";
    case Release::stale: return "stale";
  }
  return "?";
}

RunLoop::RunLoop(pipeline::Pipeline& pipeline, const LoopParams& params) : pipeline_(&pipeline), params_(params) {
  history_.reserve(kHistorySamples);
}

std::optional<FedSample> RunLoop::accept(FedSample s) {
  s.rx_ns = std::max(s.rx_ns, last_proc_ns_ + 1);
  const bool ok = s.attitude ? pipeline_->push(s.att) : pipeline_->push(s.hgt);
  if (!ok) return std::nullopt;
  if (s.attitude) newest_attitude_ns_ = std::max(newest_attitude_ns_.value_or(s.att.t_ns), s.att.t_ns);
  if (history_.size() < kHistorySamples) {
    history_.push_back(s);
  } else {
    history_[history_next_] = s;
    history_next_ = (history_next_ + 1) % kHistorySamples;
  }
  return s;
}

std::optional<FedSample> RunLoop::feed(const AttitudeSample& sample, std::int64_t rx_ns) {
  FedSample s;
  s.attitude = true;
  s.att = recording::as_recorded(sample);
  s.rx_ns = rx_ns;
  return accept(s);
}

std::optional<FedSample> RunLoop::feed(const HeightSample& sample, std::int64_t rx_ns) {
  FedSample s;
  s.attitude = false;
  s.hgt = recording::as_recorded(sample);
  s.rx_ns = rx_ns;
  return accept(s);
}

Release RunLoop::ready(std::int64_t t_ns, std::int64_t now_ns) const noexcept {
  if (pipeline_->telemetry().covers(t_ns)) return Release::covered;
  if (now_ns >= deadline_ns(t_ns)) return Release::deadline;
  // The sample after t + latency would bracket with the newest one only within max_gap.
  if (!newest_attitude_ns_ || *newest_attitude_ns_ < t_ns + params_.latency_ns - params_.max_gap_ns)
    return Release::stale;
  return Release::wait;
}

const pipeline::FrameResult& RunLoop::process(const cv::Mat& grey, std::int64_t t_ns, std::int64_t proc_ns) {
  last_proc_ns_ = std::max(proc_ns, last_proc_ns_ + 1);
  ++frames_;
  return pipeline_->process(grey, t_ns);
}

std::vector<FedSample> RunLoop::replace_pipeline(pipeline::Pipeline& pipeline, const LoopParams& params) {
  std::vector<FedSample> kept;
  kept.reserve(history_.size());
  for (std::size_t i = 0; i < history_.size(); ++i) kept.push_back(history_[(history_next_ + i) % history_.size()]);
  pipeline_ = &pipeline;
  params_ = params;
  newest_attitude_ns_.reset();
  history_.clear();
  history_next_ = 0;
  std::vector<FedSample> fed;
  fed.reserve(kept.size());
  for (const FedSample& s : kept) {
    // Already as recorded; their receive times stay (all before the next frame).
    const bool ok = s.attitude ? pipeline_->push(s.att) : pipeline_->push(s.hgt);
    if (!ok) continue;
    if (s.attitude) newest_attitude_ns_ = std::max(newest_attitude_ns_.value_or(s.att.t_ns), s.att.t_ns);
    history_.push_back(s);
    fed.push_back(s);
  }
  return fed;
}

}  // namespace tvp::runloop
