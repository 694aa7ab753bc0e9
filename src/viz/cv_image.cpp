#include "viz/cv_image.hpp"

#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace unstack::viz {

cv::Mat to_bgr(const RgbImage& image) {
  // The Image's pixels are read-only: wrap them const-correctly, convert into a new Mat.
  const cv::Mat rgb(image.height(), image.width(), CV_8UC3,
                    const_cast<Rgb8*>(image.data()));  // NOLINT: read only below
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

RgbImage to_rgb_image(const cv::Mat& bgr) {
  if (bgr.type() != CV_8UC3) throw std::invalid_argument("to_rgb_image: expects CV_8UC3");
  std::vector<Rgb8> px(static_cast<std::size_t>(bgr.rows) * static_cast<std::size_t>(bgr.cols));
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, px.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return RgbImage(bgr.cols, bgr.rows, std::move(px));
}

}  // namespace unstack::viz
