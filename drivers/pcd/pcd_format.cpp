#include "pcd_format.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "unstack/core/error.hpp"

namespace unstack::pcd {

namespace {

constexpr std::uint64_t kMaxPoints = 16384ull * 16384ull;
constexpr std::size_t kMaxHeaderBytes = 64 * 1024;
constexpr int kMaxHeaderLines = 64;

std::vector<std::string> tokens_of(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream ss(line);
  for (std::string t; ss >> t;) out.push_back(t);
  return out;
}

/// One ascii value of field `f` into `out` (f.size bytes); false when it is not a number of
/// that type.
bool parse_value(const std::string& tok, const Field& f, std::uint8_t* out) {
  const char* s = tok.c_str();
  char* end = nullptr;
  errno = 0;
  if (f.type == 'F') {
    if (f.size == 4) {
      const float v = std::strtof(s, &end);
      if (end == s || *end != '\0') return false;
      std::memcpy(out, &v, 4);
    } else {
      const double v = std::strtod(s, &end);
      if (end == s || *end != '\0') return false;
      std::memcpy(out, &v, 8);
    }
    return true;  // out of range saturates to +-inf or 0, as PCL's stream read does not fail on it
  }
  if (f.type == 'I') {
    const long long v = std::strtoll(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE) return false;
    const long long lo = f.size == 8 ? std::numeric_limits<long long>::min()
                                     : -(1ll << (8 * f.size - 1));
    const long long hi = f.size == 8 ? std::numeric_limits<long long>::max()
                                     : (1ll << (8 * f.size - 1)) - 1;
    if (v < lo || v > hi) return false;
    // Little-endian two's complement: the low f.size bytes.
    const auto u = static_cast<std::uint64_t>(v);
    for (std::uint32_t b = 0; b < f.size; ++b) out[b] = static_cast<std::uint8_t>(u >> (8 * b));
    return true;
  }
  if (tok[0] == '-') return false;
  const unsigned long long v = std::strtoull(s, &end, 10);
  if (end == s || *end != '\0' || errno == ERANGE) return false;
  if (f.size < 8 && v >> (8 * f.size) != 0) return false;
  for (std::uint32_t b = 0; b < f.size; ++b) out[b] = static_cast<std::uint8_t>(v >> (8 * b));
  return true;
}

}  // namespace

std::size_t lzf_decompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                           std::size_t out_size) {
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const std::size_t ctrl = in[ip++];
    if (ctrl < 32) {  // a run of ctrl + 1 literal bytes
      const std::size_t len = ctrl + 1;
      if (len > in_size - ip || len > out_size - op) return 0;
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
    } else {  // a back reference: length (ctrl >> 5) + 2, distance ((ctrl & 31) << 8) + next + 1
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size) return 0;
        len += in[ip++];
      }
      if (ip >= in_size) return 0;
      const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
      len += 2;
      if (back > op || len > out_size - op) return 0;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
  }
  return op;
}

Cloud read_pcd(const std::string& path, std::int64_t frame_no, bool header_only) {
  const auto bad = [&](const std::string& what) {
    return FrameError(path, "PCD header: " + what, frame_no);
  };
  const auto bad_data = [&](const std::string& what) {
    return FrameError(path, "PCD data: " + what, frame_no);
  };
  std::error_code ec;
  const std::uint64_t file_size = std::filesystem::file_size(path, ec);
  if (ec) throw FrameError(path, "cannot read (" + ec.message() + ")", frame_no);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FrameError(path, "cannot open", frame_no);

  // The header: at most kMaxHeaderLines lines within the first kMaxHeaderBytes, so a file without
  // line breaks (or a huge sparse one) is never read whole.
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(file_size, kMaxHeaderBytes)),
                   '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  if (head.empty()) throw bad("empty file");

  Cloud c;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_points = false, have_width = false;
  std::vector<std::string> names, types;
  std::vector<std::uint64_t> sizes, counts;
  std::string data;
  std::size_t pos = 0;
  for (int n = 0; data.empty(); ++n) {
    if (pos >= head.size()) {
      throw bad(head.size() == kMaxHeaderBytes ? "no DATA line in the first 64 KiB"
                                               : "no DATA line");
    }
    if (n >= kMaxHeaderLines) throw bad("no DATA line in the first 64 lines");
    const std::size_t eol = head.find('\n', pos);
    if (eol == std::string::npos && head.size() == kMaxHeaderBytes) {
      throw bad("no DATA line in the first 64 KiB");
    }
    const std::string line = head.substr(pos, eol == std::string::npos ? std::string::npos : eol - pos);
    pos = eol == std::string::npos ? head.size() : eol + 1;
    if (line.find('\0') != std::string::npos) throw bad("a NUL byte in the header (not a PCD file?)");
    auto tok = tokens_of(line);
    if (tok.empty() || tok[0][0] == '#') continue;
    const std::string key = tok[0];
    tok.erase(tok.begin());
    const auto numbers = [&] {
      std::vector<std::uint64_t> v;
      for (const auto& t : tok) {
        if (t.size() > 12 || !std::all_of(t.begin(), t.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
          throw bad(key + ": '" + t.substr(0, 20) + "' is not a count");
        }
        v.push_back(std::stoull(t));
      }
      if (v.empty()) throw bad(key + " without a value");
      return v;
    };
    if (key == "WIDTH") width = numbers()[0], have_width = true;
    else if (key == "HEIGHT") height = numbers()[0];
    else if (key == "POINTS") points = numbers()[0], have_points = true;
    else if (key == "SIZE") sizes = numbers();
    else if (key == "COUNT") counts = numbers();
    else if (key == "FIELDS" || key == "COLUMNS") names = tok;
    else if (key == "TYPE") types = tok;
    else if (key == "DATA") {
      if (tok.empty()) throw bad("DATA without an encoding");
      data = tok[0];
    }
    // VERSION, VIEWPOINT and anything else: not needed (PCL ignores unknown lines too).
  }
  if (width > kMaxPoints || height > kMaxPoints || width * height > kMaxPoints ||
      points > kMaxPoints) {
    throw bad("absurd number of points");
  }
  if (!have_points) points = width * height;
  if (names.empty() || sizes.size() != names.size() || types.size() != names.size() ||
      (!counts.empty() && counts.size() != names.size())) {
    throw bad("FIELDS, SIZE, TYPE and COUNT must be present and name the same number of fields");
  }
  if (!have_width || width == 0 || height == 0) throw bad("declares no points (WIDTH / HEIGHT)");
  if (points != width * height) {
    throw bad("POINTS " + std::to_string(points) + " is not WIDTH x HEIGHT (" +
              std::to_string(width) + " x " + std::to_string(height) + ")");
  }
  if (data == "ascii") c.encoding = Encoding::kAscii;
  else if (data == "binary") c.encoding = Encoding::kBinary;
  else if (data == "binary_compressed") c.encoding = Encoding::kBinaryCompressed;
  else throw bad("DATA '" + data.substr(0, 20) + "' is not ascii, binary or binary_compressed");

  std::uint64_t point_step = 0, values_per_point = 0, packed_step = 0;  // packed: without "_"
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::uint64_t count = counts.empty() ? 1 : counts[i];
    if (sizes[i] > 8 || count > 65536 || count == 0) throw bad("absurd field size or count");
    Field f;
    f.name = names[i];
    f.size = static_cast<std::uint32_t>(sizes[i]);
    f.count = static_cast<std::uint32_t>(count);
    f.offset = static_cast<std::uint32_t>(point_step);
    if (types[i].size() != 1 || std::string("FIU").find(types[i][0]) == std::string::npos) {
      throw bad("field '" + f.name.substr(0, 20) + "': TYPE '" + types[i].substr(0, 8) +
                "' is not F, I or U");
    }
    f.type = types[i][0];
    const bool ok_size = f.type == 'F' ? (f.size == 4 || f.size == 8)
                                       : (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!ok_size) {
      throw bad("field '" + f.name.substr(0, 20) + "': TYPE " + f.type + " of SIZE " +
                std::to_string(f.size) + " is not supported");
    }
    point_step += sizes[i] * count;
    values_per_point += count;
    if (f.name != "_") packed_step += sizes[i] * count;
    c.fields.push_back(std::move(f));
  }
  c.width = static_cast<std::uint32_t>(width);
  c.height = static_cast<std::uint32_t>(height);
  c.point_step = static_cast<std::uint32_t>(point_step);

  // What the data must hold, against what the file has left after the header.
  const std::uint64_t declared = points * point_step;
  const std::uint64_t offset = pos;
  const std::uint64_t left = file_size - offset;
  const auto too_big = [&](std::uint64_t have) {
    return bad("declares " + std::to_string(points) + " points (" + std::to_string(declared) +
               " bytes), more than the " + std::to_string(have) + " bytes of data can hold");
  };
  std::uint32_t block[2] = {0, 0};  // binary_compressed: compressed, uncompressed sizes
  in.clear();
  in.seekg(static_cast<std::streamoff>(offset));
  if (c.encoding == Encoding::kBinary) {
    if (declared > left) throw too_big(left);
  } else if (c.encoding == Encoding::kBinaryCompressed) {
    if (left < 8 || !in.read(reinterpret_cast<char*>(block), 8)) {
      throw bad("binary_compressed data without its sizes");
    }
    // LZF turns at most 3 bytes into 264; anything claiming more is not LZF.
    if (block[0] > left - 8 || block[1] > 88ull * block[0] + 264) {
      throw bad("binary_compressed sizes " + std::to_string(block[0]) + " -> " +
                std::to_string(block[1]) + " do not fit a file of " + std::to_string(file_size) +
                " bytes");
    }
    if (declared > block[1]) throw too_big(block[1]);
    if (points * packed_step != block[1]) {
      // PCL warns and goes on with a buffer of the block's size: finding A (docs/HARDENING.md).
      throw bad("binary_compressed block holds " + std::to_string(block[1]) +
                " bytes, the header's points need " + std::to_string(points * packed_step));
    }
  } else if (points * values_per_point > left) {
    throw too_big(left);  // ascii: every value takes at least one byte
  }
  if (header_only) return c;

  c.data.assign(static_cast<std::size_t>(declared), 0);
  if (c.encoding == Encoding::kBinary) {
    if (!in.read(reinterpret_cast<char*>(c.data.data()), static_cast<std::streamsize>(declared))) {
      throw bad_data("truncated point data");
    }
  } else if (c.encoding == Encoding::kBinaryCompressed) {
    std::vector<std::uint8_t> packed(block[0]);
    if (!in.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(block[0]))) {
      throw bad_data("truncated binary_compressed block");
    }
    std::vector<std::uint8_t> plain(block[1]);
    const std::size_t got = block[1] == 0 ? 0 : lzf_decompress(packed.data(), packed.size(), plain.data(), plain.size());
    if (got != block[1]) {
      throw bad_data("the binary_compressed block is not valid LZF of " + std::to_string(block[1]) +
                     " bytes");
    }
    // The block is field by field (all x, then all y, ...; "_" padding is not stored): interleave.
    std::size_t from = 0;
    for (const auto& f : c.fields) {
      if (f.name == "_") continue;
      const std::size_t bytes = std::size_t{f.size} * f.count;
      for (std::size_t i = 0; i < points; ++i, from += bytes) {
        std::memcpy(c.data.data() + i * point_step + f.offset, plain.data() + from, bytes);
      }
    }
  } else {
    // ascii: one point a line, its values in field order; a line is at most 64 bytes a value.
    const std::size_t max_line = static_cast<std::size_t>(values_per_point) * 64 + 256;
    std::string line(max_line + 1, '\0');
    std::size_t i = 0;
    std::uint64_t line_no = 0;
    while (i < points) {
      in.getline(line.data(), static_cast<std::streamsize>(line.size()));
      if (in.fail() && !in.eof() && static_cast<std::size_t>(in.gcount()) >= max_line) {
        throw bad_data("line " + std::to_string(line_no + 1) + " of the points is longer than " +
                       std::to_string(max_line) + " bytes");
      }
      if (in.gcount() == 0 && (in.eof() || in.fail())) break;
      ++line_no;
      const std::string text(line.data(), std::strlen(line.data()));
      const auto tok = tokens_of(text);
      if (tok.empty() || tok[0][0] == '#') {
        if (in.eof()) break;
        continue;
      }
      if (tok.size() != values_per_point) {
        throw bad_data("point " + std::to_string(i) + " has " + std::to_string(tok.size()) +
                       " values, the fields need " + std::to_string(values_per_point));
      }
      std::size_t t = 0;
      for (const auto& f : c.fields) {
        for (std::uint32_t k = 0; k < f.count; ++k, ++t) {
          if (!parse_value(tok[t], f, c.data.data() + i * point_step + f.offset + k * f.size)) {
            throw bad_data("point " + std::to_string(i) + ", field '" + f.name.substr(0, 20) + "': '" +
                           tok[t].substr(0, 20) + "' is not a " + f.type + std::to_string(f.size) +
                           " value");
          }
        }
      }
      ++i;
      if (in.eof()) break;
    }
    if (i < points) {
      throw bad_data("truncated point data: " + std::to_string(i) + " of " + std::to_string(points) +
                     " points");
    }
  }
  return c;
}

}  // namespace unstack::pcd
