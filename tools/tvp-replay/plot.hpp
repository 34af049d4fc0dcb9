#pragma once
// Minimal charts drawn with OpenCV (no plotting library on the board or in Debian's
// C++ set): axes with "nice" ticks, labels, lines, points, bars and a legend.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace tvp::replay {

struct Series {
  std::string label;
  std::vector<double> x, y;
  cv::Scalar colour;
  enum class Style { line, points, bars } style = Style::line;
  double bar_width = 0.0;  ///< x units, Style::bars
};

struct ChartSpec {
  std::string title, x_label, y_label;
  bool x_log = false;
  /// Fixed ranges (else from the data, padded); y_from_zero pins the lower y bound to 0.
  bool y_from_zero = false;
};

/// Draws one chart into the area of canvas (white background expected).
void draw_chart(cv::Mat& canvas, const cv::Rect& area, const ChartSpec& spec, const std::vector<Series>& series);

/// A white BGR canvas.
cv::Mat make_canvas(int width_px, int height_px);

/// Writes a PNG; throws std::runtime_error naming the file on failure.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace tvp::replay
