#include "plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tvp/recording/output_files.hpp"

namespace tvp::replay {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);

/// Tick step 1, 2 or 5 × 10^k giving about `target` intervals over the range.
double nice_step(double range, int target) {
  const double raw = range / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * mag;
}

std::string tick_text(double v, double step) {
  char buf[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 6), std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void text_centred(cv::Mat& img, const std::string& s, cv::Point c, double scale, int thick = 1) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &base);
  cv::putText(img, s, cv::Point(c.x - sz.width / 2, c.y + sz.height / 2), kFont, scale, kBlack, thick, cv::LINE_AA);
}

}  // namespace

cv::Mat make_canvas(int width_px, int height_px) { return cv::Mat(height_px, width_px, CV_8UC3, cv::Scalar(255, 255, 255)); }

void write_png(const std::string& path, const cv::Mat& image) {
  // Encode in memory and write through AtomicFile: cv::imwrite reports success for a file
  // the disk cut short.
  std::vector<std::uint8_t> png;
  bool ok = false;
  try {
    ok = cv::imencode(".png", image, png);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot encode PNG: " + e.what());
  }
  if (!ok) throw std::runtime_error(path + ": cannot encode PNG");
  recording::write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()),
                                   "tvp-replay");
}

void draw_chart(cv::Mat& canvas, const cv::Rect& area, const ChartSpec& spec, const std::vector<Series>& series) {
  cv::Mat img = canvas(area);

  auto tx = [&](double x) { return spec.x_log ? std::log10(std::max(x, 1e-12)) : x; };
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (spec.x_log && s.x[i] <= 0)) continue;
      const double half = s.style == Series::Style::bars ? s.bar_width / 2 : 0.0;
      x0 = std::min(x0, tx(s.x[i] - half));
      x1 = std::max(x1, tx(s.x[i] + half));
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (!std::isfinite(x0)) {
    x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  }
  if (spec.y_from_zero) y0 = std::min(0.0, y0);
  if (x1 - x0 < 1e-9) x0 -= 0.5, x1 += 0.5;
  if (y1 - y0 < 1e-9) y0 -= 0.5, y1 += 0.5;
  const double pad = 0.05 * (y1 - y0);
  y1 += pad;
  if (!spec.y_from_zero) y0 -= pad;
  if (!spec.x_log) {
    const double xpad = 0.01 * (x1 - x0);
    x0 -= xpad;
    x1 += xpad;
  }

  // The left margin fits the widest y tick label and the rotated axis label.
  const double ys = nice_step(y1 - y0, 6);
  int widest = 0;
  for (double y = std::ceil(y0 / ys) * ys; y <= y1 + 1e-9 * ys; y += ys) {
    int base = 0;
    widest = std::max(widest, cv::getTextSize(tick_text(y, ys), kFont, 0.45, 1, &base).width);
  }
  const int left = widest + 42, right = 20, top = 40, bottom = 60;
  const cv::Rect plot(left, top, area.width - left - right, area.height - top - bottom);

  auto px = [&](double x) {
    return plot.x + static_cast<int>(std::lround((tx(x) - x0) / (x1 - x0) * plot.width));
  };
  auto py = [&](double y) { return plot.y + plot.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * plot.height)); };

  // Grid and ticks.
  for (double y = std::ceil(y0 / ys) * ys; y <= y1 + 1e-9 * ys; y += ys) {
    const int v = py(y);
    cv::line(img, {plot.x, v}, {plot.x + plot.width, v}, kGrid, 1);
    cv::line(img, {plot.x - 5, v}, {plot.x, v}, kBlack, 1);
    const std::string t = tick_text(y, ys);
    int base = 0;
    const cv::Size sz = cv::getTextSize(t, kFont, 0.45, 1, &base);
    cv::putText(img, t, {plot.x - 8 - sz.width, v + sz.height / 2}, kFont, 0.45, kBlack, 1, cv::LINE_AA);
  }
  if (spec.x_log) {
    for (int k = static_cast<int>(std::floor(x0)); k <= static_cast<int>(std::ceil(x1)); ++k) {
      for (int m = 1; m < 10; ++m) {
        const double lx = k + std::log10(static_cast<double>(m));
        if (lx < x0 || lx > x1) continue;
        const int u = plot.x + static_cast<int>(std::lround((lx - x0) / (x1 - x0) * plot.width));
        cv::line(img, {u, plot.y}, {u, plot.y + plot.height}, m == 1 ? kGrid : cv::Scalar(242, 242, 242), 1);
        cv::line(img, {u, plot.y + plot.height}, {u, plot.y + plot.height + (m == 1 ? 6 : 3)}, kBlack, 1);
        if (m == 1 || m == 2 || m == 5) {
          text_centred(img, tick_text(std::pow(10.0, lx), std::min(1.0, std::pow(10.0, k))),
                        {u, plot.y + plot.height + 18}, 0.45);
        }
      }
    }
  } else {
    const double xs = nice_step(x1 - x0, 8);
    for (double x = std::ceil(x0 / xs) * xs; x <= x1 + 1e-9 * xs; x += xs) {
      const int u = px(x);
      cv::line(img, {u, plot.y}, {u, plot.y + plot.height}, kGrid, 1);
      cv::line(img, {u, plot.y + plot.height}, {u, plot.y + plot.height + 5}, kBlack, 1);
      text_centred(img, tick_text(x, xs), {u, plot.y + plot.height + 18}, 0.45);
    }
  }
  if (y0 < 0 && y1 > 0) cv::line(img, {plot.x, py(0)}, {plot.x + plot.width, py(0)}, cv::Scalar(160, 160, 160), 1);

  // Data, clipped to the plot rectangle.
  cv::Mat inner = img(plot);
  const cv::Point off(plot.x, plot.y);
  for (const Series& s : series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    if (s.style == Series::Style::line) {
      bool have_prev = false;
      cv::Point prev;
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          have_prev = false;
          continue;
        }
        const cv::Point p = cv::Point(px(s.x[i]), py(s.y[i])) - off;
        if (have_prev) cv::line(inner, prev, p, s.colour, 2, cv::LINE_AA);
        prev = p;
        have_prev = true;
      }
    } else if (s.style == Series::Style::points) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        cv::circle(inner, cv::Point(px(s.x[i]), py(s.y[i])) - off, 2, s.colour, cv::FILLED, cv::LINE_AA);
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const int a = px(s.x[i] - s.bar_width / 2), b = px(s.x[i] + s.bar_width / 2);
        cv::rectangle(inner, cv::Point(a, py(s.y[i])) - off, cv::Point(std::max(a + 1, b - 1), py(0)) - off, s.colour,
                      cv::FILLED);
      }
    }
  }
  cv::rectangle(img, plot, kBlack, 1);

  // Labels, title, legend.
  text_centred(img, spec.title, {area.width / 2, 18}, 0.6, 1);
  text_centred(img, spec.x_label, {plot.x + plot.width / 2, plot.y + plot.height + 44}, 0.5);
  {
    int base = 0;
    const cv::Size sz = cv::getTextSize(spec.y_label, kFont, 0.5, 1, &base);
    cv::Mat label(sz.height + base + 4, sz.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    cv::putText(label, spec.y_label, {2, sz.height + 1}, kFont, 0.5, kBlack, 1, cv::LINE_AA);
    cv::Mat rotated;
    cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int cx = 4, cy = std::max(0, plot.y + plot.height / 2 - rotated.rows / 2);
    if (cy + rotated.rows <= img.rows && cx + rotated.cols <= img.cols) {
      rotated.copyTo(img(cv::Rect(cx, cy, rotated.cols, rotated.rows)));
    }
  }
  int ly = plot.y + 16;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    int base = 0;
    const cv::Size sz = cv::getTextSize(s.label, kFont, 0.45, 1, &base);
    const int lx = plot.x + plot.width - sz.width - 36;
    cv::rectangle(img, {lx - 4, ly - sz.height - 4}, {plot.x + plot.width - 4, ly + 6}, cv::Scalar(255, 255, 255),
                  cv::FILLED);
    cv::line(img, {lx + sz.width + 6, ly - sz.height / 2}, {lx + sz.width + 26, ly - sz.height / 2}, s.colour, 3);
    cv::putText(img, s.label, {lx, ly}, kFont, 0.45, kBlack, 1, cv::LINE_AA);
    ly += sz.height + 10;
  }
}

}  // namespace tvp::replay
