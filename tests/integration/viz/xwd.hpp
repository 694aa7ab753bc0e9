// A reader for X Window Dump files (`xwd -root`), enough for Xvfb's TrueColor screens
// (24 or 32 bits per pixel; Xvfb's 24-bit screens dump 3 bytes per pixel).
#pragma once

#include <cstdint>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"

namespace unstack::testing {

/// The screen in an XWD file as RGB, or nullopt when the file is not a 24/32-bit ZPixmap dump.
inline std::optional<RgbImage> read_xwd(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  const std::vector<unsigned char> b((std::istreambuf_iterator<char>(f)),
                                     std::istreambuf_iterator<char>());
  if (b.size() < 100) return std::nullopt;
  const auto u32 = [&](std::size_t i) {  // the header is big-endian
    return static_cast<std::uint32_t>(b[i]) << 24 | static_cast<std::uint32_t>(b[i + 1]) << 16 |
           static_cast<std::uint32_t>(b[i + 2]) << 8 | static_cast<std::uint32_t>(b[i + 3]);
  };
  const std::uint32_t header_size = u32(0), format = u32(8), width = u32(16), height = u32(20),
                      byte_order = u32(28), bpp = u32(44), bytes_per_line = u32(48),
                      red_mask = u32(56), green_mask = u32(60), blue_mask = u32(64),
                      ncolors = u32(76);
  if (format != 2 || (bpp != 32 && bpp != 24) || width == 0 || height == 0) return std::nullopt;
  const std::size_t k = bpp / 8;  // bytes per pixel
  const std::size_t data = header_size + 12ull * ncolors;
  if (b.size() < data + static_cast<std::size_t>(bytes_per_line) * height) return std::nullopt;
  const auto shift = [](std::uint32_t m) {
    int s = 0;
    while (m && !(m & 1u)) {
      m >>= 1;
      ++s;
    }
    return s;
  };
  const int rs = shift(red_mask), gs = shift(green_mask), bs = shift(blue_mask);
  std::vector<Rgb8> px(static_cast<std::size_t>(width) * height);
  for (std::uint32_t y = 0; y < height; ++y) {
    for (std::uint32_t x = 0; x < width; ++x) {
      const unsigned char* p = &b[data + static_cast<std::size_t>(y) * bytes_per_line + k * x];
      std::uint32_t v = 0;
      for (std::size_t i = 0; i < k; ++i) {
        v |= static_cast<std::uint32_t>(p[i]) << (byte_order == 0 ? 8 * i : 8 * (k - 1 - i));
      }
      px[static_cast<std::size_t>(y) * width + x] =
          Rgb8{static_cast<std::uint8_t>((v & red_mask) >> rs),
               static_cast<std::uint8_t>((v & green_mask) >> gs),
               static_cast<std::uint8_t>((v & blue_mask) >> bs)};
    }
  }
  return RgbImage(static_cast<int>(width), static_cast<int>(height), std::move(px));
}

}  // namespace unstack::testing
