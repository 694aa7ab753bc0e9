#include "colour_fill.hpp"

#include <algorithm>
#include <cstdlib>

namespace unstack::segment_detail {

std::size_t colour_fill(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                        const Point3f* P, const RgbImage& rgb, int w, int h) {
  if (c.colour_fill_distance <= 0 || rgb.empty() || rgb.width() != w || rgb.height() != h) return 0;
  const Rgb8* C = rgb.data();
  // The growth writes its claims into `labels` and remembers them in the queue, so the share
  // test below can take a region's claims back without a copy of the frame.
  std::uint16_t* L = labels.data();
  const auto W = static_cast<std::size_t>(w);
  auto candidate = [&](std::size_t i) { return L[i] == 0 && !P[i].valid(); };
  // One queue entry per seed and per claimed pixel: the pixel, its seed, its distance.
  struct Entry {
    std::uint32_t pixel, seed;
    int dist;
  };
  std::vector<Entry> queue;
  // Each region's own pixels (labels are 16-bit), counted in the same pass as the seeds, by runs
  // of one label (the run's count in a register, not a load and store of own[l] per pixel).
  std::vector<std::uint32_t> own(std::size_t{1} << 16, 0);
  std::uint16_t max_label = 0;
  std::uint16_t run_label = 0;
  std::uint32_t run = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x);
      const std::uint16_t l = L[i];
      if (l != run_label) {
        own[run_label] += run;
        run_label = l;
        run = 0;
      }
      ++run;
      if (l == 0) continue;
      max_label = std::max(max_label, l);
      // The colour the growth from i compares with is that of the pixel two steps further
      // inside the region, away from the hole (the border pixel itself is often a blend of the
      // region's colour and the hole's), or i's own where that is not the region's.
      std::size_t ref = i;
      bool seed = false;
      auto inward = [&](bool hole, bool room, std::size_t r) {
        if (!hole || seed) return;
        seed = true;
        if (room && L[r] == l) ref = r;
      };
      inward(x > 0 && candidate(i - 1), x + 2 < w, i + 2);
      inward(x + 1 < w && candidate(i + 1), x >= 2, i - 2);
      inward(y > 0 && candidate(i - W), y + 2 < h, i + 2 * W);
      inward(y + 1 < h && candidate(i + W), y >= 2, i - 2 * W);
      if (seed)
        queue.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(ref), 0});
    }
  }
  own[run_label] += run;
  if (queue.empty()) return 0;
  const int dark = 3 * c.growth_chroma_min_level;  // on r + g + b
  constexpr int kDarkStep = 3 * 20;                // 20 levels of the mean, on r + g + b
  const auto chroma = static_cast<float>(c.colour_fill_chroma);
  const auto level = static_cast<float>(c.colour_fill_level);
  // Integer chromaticity and level tests (s = r + g + b): |r_a s_b - r_b s_a| + |g_a s_b -
  // g_b s_a| < chroma s_a s_b and |s_a - s_b| < level (s_a + s_b).
  auto same = [&](const Rgb8 a, const Rgb8 b) {
    const int sa = a.r + a.g + a.b, sb = b.r + b.g + b.b;
    if (sa < dark || sb < dark)
      return std::abs(sa - sb) < kDarkStep && sa < 2 * dark && sb < 2 * dark;
    const int d = std::abs(a.r * sb - b.r * sa) + std::abs(a.g * sb - b.g * sa);
    return static_cast<float>(d) < chroma * static_cast<float>(sa) * static_cast<float>(sb) &&
           static_cast<float>(std::abs(sa - sb)) < level * static_cast<float>(sa + sb);
  };
  std::vector<std::size_t> claims(static_cast<std::size_t>(max_label) + 1, 0);
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const Entry e = queue[head];
    if (e.dist >= c.colour_fill_distance) continue;
    const std::size_t i = e.pixel;
    const int x = static_cast<int>(i % W);
    const int y = static_cast<int>(i / W);
    const Rgb8 s = C[e.seed];
    const std::uint16_t l = L[i];
    auto visit = [&](std::size_t j) {
      if (!candidate(j) || !same(s, C[j])) return;
      L[j] = l;
      ++claims[l];
      queue.push_back({static_cast<std::uint32_t>(j), e.seed, e.dist + 1});
    };
    if (x + 1 < w) visit(i + 1);
    if (y + 1 < h) visit(i + W);
    if (x > 0) visit(i - 1);
    if (y > 0) visit(i - W);
  }
  // A region keeps its claims only when they are at least colour_fill_share of its own pixels:
  // a surface that returned depth on part of it (IR-dark, in speckle), not the rim of holes
  // along any object's outline.
  std::vector<std::uint8_t> keep(claims.size(), 0);
  for (std::size_t l = 1; l < claims.size(); ++l) {
    keep[l] = claims[l] > 0 &&
              static_cast<double>(claims[l]) >= c.colour_fill_share * static_cast<double>(own[l]);
  }
  std::size_t claimed = 0;
  for (const Entry& e : queue) {
    if (e.dist == 0) continue;  // a seed: the region's own pixel
    if (keep[L[e.pixel]]) {
      ++claimed;
    } else {
      L[e.pixel] = 0;
    }
  }
  return claimed;
}

}  // namespace unstack::segment_detail
