// An immutable, cheaply copied image: a width, a height and shared read-only pixels, row-major.
//
// Copies share the pixels (a reference count); nothing can change them after construction, so an
// Image may be read from any number of threads. Build the pixels in a std::vector, then move it in.
#pragma once

#include <cassert>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <vector>

namespace unstack {

struct Rgb8 {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb8&, const Rgb8&) = default;
};
static_assert(sizeof(Rgb8) == 3);

template <class T>
class Image {
 public:
  using value_type = T;

  Image() = default;
  /// Takes the pixels; throws std::invalid_argument when their count is not width * height.
  Image(int width, int height, std::vector<T> pixels)
      : width_(width), height_(height),
        pixels_(std::make_shared<const std::vector<T>>(std::move(pixels))) {
    if (width < 0 || height < 0 ||
        pixels_->size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
      throw std::invalid_argument("Image: pixel count does not match width * height");
    }
  }
  /// An image of one value.
  static Image filled(int width, int height, T value) {
    return Image(width, height,
                 std::vector<T>(static_cast<std::size_t>(width) * static_cast<std::size_t>(height),
                                value));
  }

  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  [[nodiscard]] std::size_t size() const noexcept {
    return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }
  [[nodiscard]] const T* data() const noexcept { return pixels_ ? pixels_->data() : nullptr; }
  [[nodiscard]] std::span<const T> pixels() const noexcept { return {data(), size()}; }
  [[nodiscard]] const T* row(int y) const noexcept {
    assert(y >= 0 && y < height_);
    return data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(width_);
  }
  [[nodiscard]] const T& at(int x, int y) const noexcept {
    assert(x >= 0 && x < width_);
    return row(y)[x];
  }
  [[nodiscard]] bool contains(int x, int y) const noexcept {
    return x >= 0 && y >= 0 && x < width_ && y < height_;
  }
  /// A mutable copy of the pixels, to build a derived image from.
  [[nodiscard]] std::vector<T> copy_pixels() const { return {pixels().begin(), pixels().end()}; }

  /// Pixel-wise equality (same size and same values).
  friend bool operator==(const Image& a, const Image& b) {
    if (a.width_ != b.width_ || a.height_ != b.height_) return false;
    if (a.pixels_ == b.pixels_) return true;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!(a.data()[i] == b.data()[i])) return false;
    }
    return true;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  std::shared_ptr<const std::vector<T>> pixels_;
};

/// Depth in metres; 0 means "no reading" (never NaN, so images can be filtered and compared).
using DepthImage = Image<float>;
/// Raw Kinect v1 11-bit disparity, 2047 = no reading.
using DisparityImage = Image<std::uint16_t>;
using RgbImage = Image<Rgb8>;
/// Instance labels, 0 = none.
using LabelImage = Image<std::uint16_t>;

}  // namespace unstack
