// A procedural aerial view of a town, for the stream benchmark: there is no real photo in
// the repository, so this draws what makes a town hard for the detector (many sharp,
// high-contrast dark blobs of target-like sizes) rather than tvp::sim's soft rural ground:
// a street grid (asphalt with lane marks), blocks of buildings (roofs of varied albedo with
// ridge lines and roof texture, each casting a hard shadow), parked cars (dark and light),
// trees (dark textured crowns with shadows) and grass/gravel texture between them. Values
// are 8-bit DN like the renderer's (albedo 1 ≈ 230 DN). Deterministic for a seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace tvp::bench {

/// Town mosaic of w×h px at `px_per_m` (12 px/m ≈ a 1920-px frame 160 m wide, ~110 m up with
/// a 70° lens). Streets every ~60–90 m, buildings 8–30 m, cars 4.5×1.8 m, trees 3–8 m.
inline cv::Mat make_town(int w, int h, double px_per_m, unsigned seed) {
  std::mt19937 rng(seed);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  const auto m = [&](double metres) { return static_cast<int>(std::lround(metres * px_per_m)); };
  cv::Mat img(h, w, CV_8UC1);
  // Ground between the buildings: grass/gravel, mid-grey with fine texture.
  cv::Mat noise(h, w, CV_32F);
  cv::randn(noise, 0, 1);
  cv::Mat coarse;
  cv::GaussianBlur(noise, coarse, cv::Size(0, 0), 6.0);
  cv::Mat ground = 105 + 12 * noise + 300 * coarse;
  ground.convertTo(img, CV_8U);

  const cv::Point2d sun(0.6, 0.35);  // shadow direction and length per metre of height
  auto shadowed_rect = [&](cv::Rect r, double height_m, int roof_dn) {
    const cv::Point off(static_cast<int>(sun.x * m(height_m)), static_cast<int>(sun.y * m(height_m)));
    cv::fillConvexPoly(img, std::vector<cv::Point>{r.tl(), r.tl() + off, cv::Point(r.br().x, r.y) + off,
                                                   r.br() + off, cv::Point(r.x, r.br().y) + off, cv::Point(r.x, r.br().y)},
                       cv::Scalar(35));
    cv::rectangle(img, r, cv::Scalar(roof_dn), cv::FILLED);
  };

  // Street grid.
  std::vector<int> xs{0}, ys{0};
  while (xs.back() < w) xs.push_back(xs.back() + m(uni(60, 90)));
  while (ys.back() < h) ys.push_back(ys.back() + m(uni(60, 90)));
  const int road = m(9);
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    for (std::size_t j = 0; j + 1 < ys.size(); ++j) {
      const cv::Rect block(xs[i] + road / 2, ys[j] + road / 2, xs[i + 1] - xs[i] - road, ys[j + 1] - ys[j] - road);
      // Buildings along the block, with gaps; some blocks are parks (trees only).
      const bool park = uni(0, 1) < 0.15;
      if (!park) {
        for (int y = block.y + m(2); y < block.br().y - m(8); y += m(uni(10, 24))) {
          for (int x = block.x + m(2); x < block.br().x - m(8); x += m(uni(10, 26))) {
            const cv::Rect b(x, y, m(uni(7, 20)), m(uni(7, 18)));
            const cv::Rect r = b & block;
            if (r.area() < m(6) * m(6)) continue;
            const int roof = static_cast<int>(uni(0, 1) < 0.3 ? uni(40, 80) : uni(110, 215));
            shadowed_rect(r, uni(4, 18), roof);
            if (r.width > r.height) {  // ridge line and roof tiles
              cv::line(img, cv::Point(r.x, r.y + r.height / 2), cv::Point(r.br().x, r.y + r.height / 2),
                       cv::Scalar(std::max(0, roof - 40)), std::max(1, m(0.3)));
            } else {
              cv::line(img, cv::Point(r.x + r.width / 2, r.y), cv::Point(r.x + r.width / 2, r.br().y),
                       cv::Scalar(std::max(0, roof - 40)), std::max(1, m(0.3)));
            }
            if (uni(0, 1) < 0.4) {  // skylight / chimney / AC unit: small dark square
              const int s = m(uni(0.8, 2.0));
              cv::rectangle(img, cv::Rect(r.x + r.width / 4, r.y + r.height / 4, s, s), cv::Scalar(25), cv::FILLED);
            }
          }
        }
      }
      const int trees = park ? 25 : 6;
      for (int t = 0; t < trees; ++t) {
        const cv::Point c(static_cast<int>(uni(block.x, block.br().x)), static_cast<int>(uni(block.y, block.br().y)));
        const int rad = m(uni(1.5, 4.0));
        cv::circle(img, c + cv::Point(m(3 * sun.x), m(3 * sun.y)), rad, cv::Scalar(30), cv::FILLED);
        cv::circle(img, c, rad, cv::Scalar(uni(50, 80)), cv::FILLED);
      }
    }
  }
  // Asphalt, lane marks, cars.
  for (int x : xs) {
    cv::rectangle(img, cv::Rect(x - road / 2, 0, road, h), cv::Scalar(70), cv::FILLED);
    for (int y = 0; y < h; y += m(6)) cv::line(img, cv::Point(x, y), cv::Point(x, y + m(3)), cv::Scalar(200), std::max(1, m(0.15)));
  }
  for (int y : ys) {
    cv::rectangle(img, cv::Rect(0, y - road / 2, w, road), cv::Scalar(70), cv::FILLED);
    for (int x = 0; x < w; x += m(6)) cv::line(img, cv::Point(x, y), cv::Point(x + m(3), y), cv::Scalar(200), std::max(1, m(0.15)));
  }
  for (int c = 0; c < static_cast<int>(xs.size() * ys.size() * 8); ++c) {
    const bool vertical = uni(0, 1) < 0.5;
    const int along = static_cast<int>(uni(0, vertical ? h : w));
    const int lane = (uni(0, 1) < 0.5 ? -1 : 1) * m(2.8);
    const int street = vertical ? xs[rng() % xs.size()] : ys[rng() % ys.size()];
    const cv::Size sz = vertical ? cv::Size(m(1.8), m(4.5)) : cv::Size(m(4.5), m(1.8));
    const cv::Point tl = vertical ? cv::Point(street + lane - sz.width / 2, along) : cv::Point(along, street + lane - sz.height / 2);
    const int dn = static_cast<int>(uni(0, 1) < 0.5 ? uni(15, 45) : uni(170, 225));
    cv::rectangle(img, cv::Rect(tl, sz), cv::Scalar(dn), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.7);  // lens
  return img;
}

}  // namespace tvp::bench
