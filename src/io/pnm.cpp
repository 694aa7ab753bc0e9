#include "unstack/io/pnm.hpp"

#include <bit>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>

#include "unstack/core/error.hpp"

namespace unstack::pnm {

static_assert(std::endian::native == std::endian::little,
              "Kinect dumps are little-endian; a big-endian host needs byte swapping here");

std::vector<std::uint8_t> read_file(const std::string& path, std::size_t max_bytes) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  if (std::fseek(f.get(), 0, SEEK_END) != 0) throw InputError(path, "cannot seek");
  const long size = std::ftell(f.get());
  if (size < 0) throw InputError(path, "cannot tell the file size (not a regular file?)");
  if (static_cast<std::size_t>(size) > max_bytes) {
    throw InputError(path, "file is " + std::to_string(size) + " bytes, more than the " +
                               std::to_string(max_bytes) + " expected");
  }
  std::rewind(f.get());
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (!bytes.empty() && std::fread(bytes.data(), 1, bytes.size(), f.get()) != bytes.size()) {
    throw InputError(path, "read failed");
  }
  return bytes;
}

Header parse_header(const std::string& path, const std::vector<std::uint8_t>& b) {
  Header h;
  if (b.size() < 2 || b[0] != 'P' || (b[1] != '5' && b[1] != '6')) {
    throw InputError(path, "not a binary PGM/PPM (expected magic P5 or P6)");
  }
  h.kind = static_cast<char>(b[1]);
  std::size_t i = 2;
  auto read_number = [&](const char* what) {
    // Skip white space and comments.
    for (;;) {
      while (i < b.size() && std::isspace(b[i])) ++i;
      if (i < b.size() && b[i] == '#') {
        while (i < b.size() && b[i] != '\n') ++i;
        continue;
      }
      break;
    }
    if (i >= b.size() || !std::isdigit(b[i])) {
      throw InputError(path, std::string("header: expected the ") + what + " at byte " +
                                 std::to_string(i));
    }
    long v = 0;
    while (i < b.size() && std::isdigit(b[i])) {
      v = v * 10 + (b[i] - '0');
      if (v > 1'000'000) throw InputError(path, std::string("header: absurd ") + what);
      ++i;
    }
    return static_cast<int>(v);
  };
  h.width = read_number("width");
  h.height = read_number("height");
  h.maxval = read_number("maxval");
  if (i >= b.size() || !std::isspace(b[i])) {
    throw InputError(path, "header: no white space after maxval (truncated?)");
  }
  ++i;  // exactly one white-space byte separates the header from the pixels
  h.data_offset = i;
  if (h.width <= 0 || h.height <= 0 || h.width > 16384 || h.height > 16384) {
    throw InputError(path, "header: absurd dimensions " + std::to_string(h.width) + "x" +
                               std::to_string(h.height));
  }
  if (h.maxval <= 0 || h.maxval > 65535) {
    throw InputError(path, "header: maxval " + std::to_string(h.maxval) + " is not 1..65535");
  }
  return h;
}

namespace {

void check_size(const std::string& path, const Header& h, int width, int height) {
  if ((width > 0 && h.width != width) || (height > 0 && h.height != height)) {
    throw InputError(path, "image is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                               ", expected " + std::to_string(width) + "x" +
                               std::to_string(height));
  }
}

void check_data(const std::string& path, const std::vector<std::uint8_t>& bytes, const Header& h,
                std::size_t need) {
  const std::size_t have = bytes.size() - h.data_offset;
  if (have < need) {
    throw InputError(path, "truncated pixel data: " + std::to_string(have) + " bytes of " +
                               std::to_string(need));
  }
}

void write_all(const std::string& path, const std::string& header, const void* data,
               std::size_t n) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!f) throw InputError(path, std::string("cannot create: ") + std::strerror(errno));
  if (std::fwrite(header.data(), 1, header.size(), f.get()) != header.size() ||
      std::fwrite(data, 1, n, f.get()) != n || std::fflush(f.get()) != 0) {
    throw InputError(path, std::string("write failed: ") + std::strerror(errno));
  }
}

}  // namespace

Image<std::uint16_t> read_p5_u16le(const std::string& path, int width, int height) {
  return decode_p5_u16le(path, read_file(path), width, height);
}

RgbImage read_p6(const std::string& path, int width, int height) {
  return decode_p6(path, read_file(path), width, height);
}

Image<std::uint16_t> decode_p5_u16le(const std::string& path, const std::vector<std::uint8_t>& bytes,
                                     int width, int height) {
  const Header h = parse_header(path, bytes);
  if (h.kind != '5') throw InputError(path, "expected a P5 (grey) image, found P6");
  if (h.maxval != 65535) {
    throw InputError(path, "maxval is " + std::to_string(h.maxval) + ", expected 65535 (16-bit)");
  }
  check_size(path, h, width, height);
  const std::size_t n = static_cast<std::size_t>(h.width) * static_cast<std::size_t>(h.height);
  check_data(path, bytes, h, n * 2);
  std::vector<std::uint16_t> px(n);
  std::memcpy(px.data(), bytes.data() + h.data_offset, n * 2);
  return {h.width, h.height, std::move(px)};
}

RgbImage decode_p6(const std::string& path, const std::vector<std::uint8_t>& bytes, int width,
                   int height) {
  const Header h = parse_header(path, bytes);
  if (h.kind != '6') throw InputError(path, "expected a P6 (RGB) image, found P5");
  if (h.maxval != 255) {
    throw InputError(path, "maxval is " + std::to_string(h.maxval) + ", expected 255 (8-bit)");
  }
  check_size(path, h, width, height);
  const std::size_t n = static_cast<std::size_t>(h.width) * static_cast<std::size_t>(h.height);
  check_data(path, bytes, h, n * 3);
  std::vector<Rgb8> px(n);
  std::memcpy(px.data(), bytes.data() + h.data_offset, n * 3);
  return {h.width, h.height, std::move(px)};
}

void write_p5_u16le(const std::string& path, const Image<std::uint16_t>& image) {
  const std::string header =
      "P5 " + std::to_string(image.width()) + " " + std::to_string(image.height()) + " 65535\n";
  write_all(path, header, image.data(), image.size() * 2);
}

void write_p6(const std::string& path, const RgbImage& image) {
  const std::string header =
      "P6 " + std::to_string(image.width()) + " " + std::to_string(image.height()) + " 255\n";
  write_all(path, header, image.data(), image.size() * 3);
}

}  // namespace unstack::pnm
