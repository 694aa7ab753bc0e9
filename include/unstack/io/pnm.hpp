// Binary PGM (P5) and PPM (P6) as Kinect recorders write them.
//
// Kinect dumps (libfreenect's fakenect recorder, NYU Depth v2 raw) store 16-bit P5 in *host* byte
// order (little-endian on x86), not the big-endian order of the PNM standard; OpenCV's imread
// byte-swaps them, so these readers are used instead.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"

namespace unstack::pnm {

struct Header {
  char kind = 0;  ///< '5' (P5, grey) or '6' (P6, RGB)
  int width = 0;
  int height = 0;
  int maxval = 0;
  std::size_t data_offset = 0;  ///< byte offset of the first pixel
};

/// Parses a P5/P6 header (comments allowed) from the start of `bytes`. Throws InputError naming
/// `path` and what is wrong (bad magic, bad number, absurd dimensions, missing data).
Header parse_header(const std::string& path, const std::vector<std::uint8_t>& bytes);

/// Reads a whole file; throws InputError naming it when it cannot be read. `max_bytes` guards
/// against reading a huge file by mistake.
std::vector<std::uint8_t> read_file(const std::string& path, std::size_t max_bytes = 64u << 20);

/// A 16-bit little-endian P5 (maxval 65535), e.g. raw Kinect disparity. When `width`/`height` are
/// positive the image must have exactly that size. Throws InputError (truncated data, wrong size,
/// wrong kind or maxval) naming the file.
Image<std::uint16_t> read_p5_u16le(const std::string& path, int width = 0, int height = 0);
/// An 8-bit P6 (maxval 255). Size check as above.
RgbImage read_p6(const std::string& path, int width = 0, int height = 0);

/// The same two readers over bytes already in memory (a whole file); `path` only names the source
/// in error messages. Bytes after the pixel data are ignored, as by the file readers.
Image<std::uint16_t> decode_p5_u16le(const std::string& path, const std::vector<std::uint8_t>& bytes,
                                     int width = 0, int height = 0);
RgbImage decode_p6(const std::string& path, const std::vector<std::uint8_t>& bytes, int width = 0,
                   int height = 0);

/// Writers of the same formats; the file is written whole to `path` (throws InputError on failure).
void write_p5_u16le(const std::string& path, const Image<std::uint16_t>& image);
void write_p6(const std::string& path, const RgbImage& image);

}  // namespace unstack::pnm
