// The PCD decoder of drivers/pcd (no PCL): the header, and the point data of the three encodings
// the project accepts (ascii, binary, binary_compressed with LZF), decoded into PCL's in-memory
// layout (one record of `point_step` bytes per point, fields at their offsets) so the values are
// the ones PCL's PCDReader gives. Every size is checked against the file before anything is
// allocated: a header cannot make it allocate more than a small multiple of the file's size
// (docs/HARDENING.md). Internal to the driver; tests include it from drivers/pcd.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace unstack::pcd {

struct Field {
  std::string name;
  std::uint32_t size = 0;   ///< bytes of one value: 1, 2, 4 or 8
  char type = 'F';          ///< 'F' float, 'I' signed, 'U' unsigned
  std::uint32_t count = 1;  ///< values per point
  std::uint32_t offset = 0; ///< byte offset in the point record
  [[nodiscard]] bool is(char t, std::uint32_t s) const { return type == t && size == s; }
};

enum class Encoding { kAscii, kBinary, kBinaryCompressed };

struct Cloud {
  std::vector<Field> fields;
  std::uint32_t width = 0, height = 0;
  std::uint32_t point_step = 0;  ///< bytes of one point record (sum of size x count)
  Encoding encoding = Encoding::kAscii;
  std::vector<std::uint8_t> data;  ///< width x height x point_step bytes (empty for a header only)

  [[nodiscard]] const Field* field(const std::string& name) const {
    for (const auto& f : fields) {
      if (f.name == name) return &f;
    }
    return nullptr;
  }
  [[nodiscard]] std::size_t points() const { return std::size_t{width} * height; }
};

/// Reads `path`: its header only (`header_only`), or the header and every point. Throws
/// FrameError(path, "PCD ...: what is wrong", frame_no) for anything it does not accept.
Cloud read_pcd(const std::string& path, std::int64_t frame_no, bool header_only = false);

/// LZF decompression (the format PCL writes, liblzf's): decodes `in` into `out`, never reading
/// or writing outside either. Returns the bytes written, or 0 when `in` is not valid LZF or does
/// not fit `out`.
std::size_t lzf_decompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                           std::size_t out_size);

}  // namespace unstack::pcd
