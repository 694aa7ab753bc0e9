// Conversions between unstack's RgbImage and OpenCV's BGR cv::Mat (src/viz only).
#pragma once

#include <opencv2/core.hpp>

#include "unstack/core/image.hpp"

namespace unstack::viz {

/// A new BGR 8-bit 3-channel Mat with the image's pixels.
cv::Mat to_bgr(const RgbImage& image);
/// An RgbImage from a BGR 8-bit 3-channel Mat.
RgbImage to_rgb_image(const cv::Mat& bgr);

}  // namespace unstack::viz
