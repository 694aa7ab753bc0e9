#include "unstack/depth/depth_stage.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <random>
#include <stdexcept>
#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#endif

#include "unstack/core/error.hpp"

namespace unstack {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// kinect_sigma_z (depth_stage.hpp) in single precision: sigma_z = kSigmaZ0 + kSigmaZ2 (z -
/// kSigmaZRef)^2. The scalar rules and their vector twins below take these same constants, which
/// is what keeps their results bit-identical.
constexpr float kSigmaZ0 = 0.0012f, kSigmaZ2 = 0.0019f, kSigmaZRef = 0.4f;

// ---- fast building blocks (own code, no OpenCV) ----

/// The vector loops below are also compiled for AVX2 and chosen at run time when the CPU has it
/// (the project builds for baseline x86-64). AVX2 without FMA: the same IEEE single operations
/// per element as the SSE2 code, so the results are bit-identical on either path.
/// Not under ThreadSanitizer: GCC's resolver of a target_clones function is an IFUNC that the
/// dynamic loader runs while relocating the program, before TSan's runtime is set up, and the
/// instrumented resolver crashes there (every program linking this file died with SIGSEGV in
/// `window_max_min [clone .resolver]` before main). ASan and UBSan builds keep the clones.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define UNSTACK_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#define UNSTACK_AVX2_DISPATCH 1
#else
#define UNSTACK_VECTOR_CLONES
#define UNSTACK_AVX2_DISPATCH 0
#endif

/// Scratch buffers reused across calls on one thread (no allocation per frame after the first).
struct Scratch {
  std::vector<float> a, m, wy, wxb, ha, hm, mx, mn, vmax, vmin, rbuf;
  std::vector<std::uint32_t> ia, im, fd, ca, cm;
  std::vector<std::uint8_t> diff;
  std::vector<std::uint64_t> valid_bits, quadrant_bits;  // SpeckleQuadrants
  std::vector<std::uint8_t> speckle_near;  // the further speckle passes: holes to test again
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

template <class V>
void ensure(V& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Rows filtered together by the horizontal recursion (lanes of the interleaved block).
constexpr std::size_t kLanes = 16;

/// Copies `rows` (<= kLanes) rows of width W starting at src (row stride W) into the interleaved
/// block dst[x * kLanes + k]; lanes >= rows are zeroed. `back` copies the other way.
void to_block(const float* src, std::size_t W, std::size_t rows, float* dst) {
  std::size_t x0 = 0;
#if defined(__SSE2__)
  if (rows == kLanes) {
    for (; x0 + 4 <= W; x0 += 4) {
      for (std::size_t k = 0; k < kLanes; k += 4) {
        __m128 r0 = _mm_loadu_ps(src + (k + 0) * W + x0);
        __m128 r1 = _mm_loadu_ps(src + (k + 1) * W + x0);
        __m128 r2 = _mm_loadu_ps(src + (k + 2) * W + x0);
        __m128 r3 = _mm_loadu_ps(src + (k + 3) * W + x0);
        _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
        _mm_storeu_ps(dst + (x0 + 0) * kLanes + k, r0);
        _mm_storeu_ps(dst + (x0 + 1) * kLanes + k, r1);
        _mm_storeu_ps(dst + (x0 + 2) * kLanes + k, r2);
        _mm_storeu_ps(dst + (x0 + 3) * kLanes + k, r3);
      }
    }
  }
#endif
  for (std::size_t x = x0; x < W; ++x) {
    for (std::size_t k = 0; k < kLanes; ++k) dst[x * kLanes + k] = k < rows ? src[k * W + x] : 0.0f;
  }
}
void from_block(const float* src, std::size_t W, std::size_t rows, float* dst) {
  std::size_t x0 = 0;
#if defined(__SSE2__)
  if (rows == kLanes) {
    for (; x0 + 4 <= W; x0 += 4) {
      for (std::size_t k = 0; k < kLanes; k += 4) {
        __m128 r0 = _mm_loadu_ps(src + (x0 + 0) * kLanes + k);
        __m128 r1 = _mm_loadu_ps(src + (x0 + 1) * kLanes + k);
        __m128 r2 = _mm_loadu_ps(src + (x0 + 2) * kLanes + k);
        __m128 r3 = _mm_loadu_ps(src + (x0 + 3) * kLanes + k);
        _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
        _mm_storeu_ps(dst + (k + 0) * W + x0, r0);
        _mm_storeu_ps(dst + (k + 1) * W + x0, r1);
        _mm_storeu_ps(dst + (k + 2) * W + x0, r2);
        _mm_storeu_ps(dst + (k + 3) * W + x0, r3);
      }
    }
  }
#endif
  for (std::size_t x = x0; x < W; ++x) {
    for (std::size_t k = 0; k < rows; ++k) dst[k * W + x] = src[x * kLanes + k];
  }
}

/// Running maximum of `hi` (0 where no reading) and minimum of the valid depths over a (2r+1)^2
/// window clipped to the image (outside counts as neutral: 0 for the maximum, +inf for the
/// minimum). Vertical pass: van Herk / Gil-Werman (about three comparisons per pixel whatever r,
/// vectorised across x); horizontal pass: log-step doubling on a padded row (ceil(log2(2r+1)) + 1
/// shifted max/min per pixel, vectorised).
///
/// Streamed by blocks of k = 2r + 1 padded rows: output row y needs the suffix extremes of y's
/// block and the prefix extremes of the next block's row y + 2r, so only the suffix rows of one
/// block and the prefix rows of two are kept (~0.3 MB at VGA, r = 8, in L2) instead of four
/// frame-sized arrays swept from memory; each output row's horizontal pass follows at once.
UNSTACK_VECTOR_CLONES void window_max_min(const float* depth, int w, int h, int r, float* out_max,
                                          float* out_min, Scratch& s) {
  const int k = 2 * r + 1;
  const auto W = static_cast<std::size_t>(w);
  const auto K = static_cast<std::size_t>(k);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  // Padded rows [-r, h + r) in blocks of k; the window of output row y is padded rows
  // [y, y + 2r]: the suffix of y's block from y, and the prefix of the block of y + 2r (the next
  // one, or y's own when y starts its block) up to y + 2r.
  ensure(s.vmax, 3 * K * W);
  ensure(s.vmin, 3 * K * W);
  float* const smax = s.vmax.data();  // suffix extremes of block b
  float* const smin = s.vmin.data();
  float* gmax[2] = {smax + K * W, smax + 2 * K * W};  // prefix extremes of blocks b, b + 1
  float* gmin[2] = {smin + K * W, smin + 2 * K * W};
  auto hi_row = [&](int i) -> const float* {
    return i >= r && i < r + h ? depth + static_cast<std::size_t>(i - r) * W : nullptr;
  };
  // The minimum's source: the depth where measured, else +inf.
  auto lo = [&](float z) { return z > 0.0f ? z : kInf; };
  auto prefix = [&](int b, float* gm, float* gn) {
    for (int j = 0; j < k; ++j) {
      const float* vh = hi_row(b * k + j);
      float* m = gm + static_cast<std::size_t>(j) * W;
      float* n = gn + static_cast<std::size_t>(j) * W;
      if (j == 0) {
        for (std::size_t x = 0; x < W; ++x) {
          m[x] = vh ? vh[x] : 0.0f;
          n[x] = vh ? lo(vh[x]) : kInf;
        }
      } else if (vh) {
        const float* pm = m - W;
        const float* pn = n - W;
        for (std::size_t x = 0; x < W; ++x) {
          m[x] = std::max(pm[x], vh[x]);
          n[x] = std::min(pn[x], lo(vh[x]));
        }
      } else {
        std::copy(m - W, m, m);
        std::copy(n - W, n, n);
      }
    }
  };
  auto suffix = [&](int b) {
    for (int j = k - 1; j >= 0; --j) {
      const float* vh = hi_row(b * k + j);
      float* m = smax + static_cast<std::size_t>(j) * W;
      float* n = smin + static_cast<std::size_t>(j) * W;
      if (j == k - 1) {
        for (std::size_t x = 0; x < W; ++x) {
          m[x] = vh ? vh[x] : 0.0f;
          n[x] = vh ? lo(vh[x]) : kInf;
        }
      } else if (vh) {
        const float* pm = m + W;
        const float* pn = n + W;
        for (std::size_t x = 0; x < W; ++x) {
          m[x] = std::max(pm[x], vh[x]);
          n[x] = std::min(pn[x], lo(vh[x]));
        }
      } else {
        std::copy(m + W, m + 2 * W, m);
        std::copy(n + W, n + 2 * W, n);
      }
    }
  };
  // Horizontal: per row, the vertical result padded by r neutral pixels either side, then
  // doubling: after step j the value at x is the extreme over [x, x + 2^j).
  int p = 1;
  while (2 * p <= k) p *= 2;
  const std::size_t wp = W + 2 * static_cast<std::size_t>(r);
  ensure(s.rbuf, 4 * wp);
  float* bm = s.rbuf.data();
  float* bn = bm + wp;
  float* tm = bn + wp;
  float* tn = tm + wp;
  const auto R = static_cast<std::size_t>(r);
  auto horizontal = [&](int y, const float* a1, const float* a2, const float* e1,
                        const float* e2) {
    std::fill(bm, bm + R, 0.0f);
    std::fill(bn, bn + R, kInf);
    std::fill(bm + R + W, bm + wp, 0.0f);
    std::fill(bn + R + W, bn + wp, kInf);
    for (std::size_t x = 0; x < W; ++x) {
      bm[R + x] = std::max(a1[x], e1[x]);
      bn[R + x] = std::min(a2[x], e2[x]);
    }
    std::size_t len = wp;  // valid entries of the current level
    // The levels alternate between the two buffer pairs (no copy back).
    float* cm = bm;
    float* cn = bn;
    float* nm = tm;
    float* nn = tn;
    for (int q = 1; q < p; q *= 2) {
      const auto Q = static_cast<std::size_t>(q);
      len -= Q;
      for (std::size_t x = 0; x < len; ++x) {
        nm[x] = std::max(cm[x], cm[x + Q]);
        nn[x] = std::min(cn[x], cn[x + Q]);
      }
      std::swap(cm, nm);
      std::swap(cn, nn);
    }
    // Window of output x: padded [x, x + 2r] = [x, x + p) u [x + k - p, x + k).
    const auto off = static_cast<std::size_t>(k - p);
    float* om = out_max + static_cast<std::size_t>(y) * W;
    float* on = out_min + static_cast<std::size_t>(y) * W;
    for (std::size_t x = 0; x < W; ++x) {
      om[x] = std::max(cm[x], cm[x + off]);
      on[x] = std::min(cn[x], cn[x + off]);
    }
  };
  int cur = 0;
  if (h > 0) prefix(0, gmax[cur], gmin[cur]);
  for (int b = 0; b * k < h; ++b) {
    suffix(b);
    const int nxt = 1 - cur;
    prefix(b + 1, gmax[nxt], gmin[nxt]);
    for (int j = 0; j < k && b * k + j < h; ++j) {
      const std::size_t o = static_cast<std::size_t>(j) * W;
      // Row y + 2r of padded rows: the last of block b when j == 0, else row j - 1 of block b + 1.
      const float* e1 = j == 0 ? gmax[cur] + (K - 1) * W : gmax[nxt] + (o - W);
      const float* e2 = j == 0 ? gmin[cur] + (K - 1) * W : gmin[nxt] + (o - W);
      horizontal(b * k + j, smax + o, smin + o, e1, e2);
    }
    cur = nxt;
  }
}

/// Domain-transform recursive filter (Gastal and Oliveira 2011) of the channels a (depth times
/// validity) and m (validity), in place, guided by RGB: `iterations` horizontal + vertical passes
/// with the sigma_H schedule of the paper. The range distance is the L1 RGB difference of
/// neighbours (0..765). The filter is normalised (it keeps constants), so m becomes the
/// guide-weighted share of valid pixels and a / m the guide-weighted mean depth.
///
/// Speed: the feedback weight of iteration i + 1 is the square of iteration i's (sigma_H halves),
/// so the weights are looked up once and squared in place; the horizontal recursion runs on
/// blocks of kLanes rows transposed into an interleaved buffer (x-major), so that one step along
/// x is a vector operation over kLanes rows; the vertical recursion is vectorised across x; the
/// passes are interleaved block by block (below) so that the frame is swept from memory twice
/// per iteration instead of three times, the weights squared during the sweeps.
UNSTACK_VECTOR_CLONES void domain_transform(const Rgb8* rgb, int w, int h, double sigma_s,
                                            double sigma_r, int iterations, float* a, float* m,
                                            Scratch& s) {
  const auto W = static_cast<std::size_t>(w);
  const auto H = static_cast<std::size_t>(h);
  const std::size_t n = W * H;
  const std::size_t blocks = (H + kLanes - 1) / kLanes;
  ensure(s.wy, n);
  ensure(s.wxb, blocks * kLanes * W);
  ensure(s.ha, kLanes * W);
  ensure(s.hm, kLanes * W);
  const int N = std::max(1, iterations);
  std::array<float, 766> lut{};
  {
    const double sigma_h =
        sigma_s * std::sqrt(3.0) * std::pow(2.0, N - 1) / std::sqrt(std::pow(4.0, N) - 1.0);
    const double base = std::exp(-std::sqrt(2.0) / sigma_h);
    for (std::size_t d = 0; d < lut.size(); ++d) {
      lut[d] = static_cast<float>(std::pow(base, 1.0 + sigma_s / sigma_r * static_cast<double>(d)));
    }
  }
  // Weights of the first iteration: horizontal (pixel x from x - 1) straight into the block
  // layout, vertical (row y from y - 1) row-major; weight 0 where there is no left / upper
  // neighbour and in padding lanes.
  float* wxb = s.wxb.data();
  // Every entry with x >= 1 of a lane holding a row is written below: zero x = 0 of each block
  // and the padding lanes of the last one.
  for (std::size_t b = 0; b < blocks; ++b) std::fill_n(wxb + b * kLanes * W, kLanes, 0.0f);
  const std::size_t last_rows = blocks > 0 ? H - (blocks - 1) * kLanes : kLanes;
  if (last_rows < kLanes) {
    float* last = wxb + (blocks - 1) * kLanes * W;
    for (std::size_t x = 0; x < W; ++x) {
      std::fill(last + x * kLanes + last_rows, last + (x + 1) * kLanes, 0.0f);
    }
  }
  // The per-channel absolute differences are taken on the interleaved bytes (16 at a time),
  // then summed per pixel: the L1 RGB distance |dr| + |dg| + |db| (0..765).
  ensure(s.diff, 3 * W);
  std::uint8_t* ad = s.diff.data();
  auto absdiff_bytes = [](const std::uint8_t* p, const std::uint8_t* q, std::size_t len,
                          std::uint8_t* out) {
    std::size_t k = 0;
#if defined(__SSE2__)
    for (; k + 16 <= len; k += 16) {
      const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + k));
      const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(q + k));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + k),
                       _mm_or_si128(_mm_subs_epu8(a, b), _mm_subs_epu8(b, a)));
    }
#endif
    for (; k < len; ++k) out[k] = static_cast<std::uint8_t>(p[k] > q[k] ? p[k] - q[k] : q[k] - p[k]);
  };
  for (std::size_t y = 0; y < H; ++y) {
    const Rgb8* row = rgb + y * W;
    const auto* rb = reinterpret_cast<const std::uint8_t*>(row);
    float* blk = wxb + (y / kLanes) * kLanes * W + (y % kLanes);
    if (W > 1) {
      // ad[3 (x - 1) + c] = |row[x].c - row[x - 1].c| for x >= 1.
      absdiff_bytes(rb + 3, rb, 3 * (W - 1), ad);
      for (std::size_t x = 1; x < W; ++x) {
        const std::uint8_t* e = ad + 3 * (x - 1);
        blk[x * kLanes] = lut[std::size_t{e[0]} + e[1] + e[2]];
      }
    }
    float* wyr = s.wy.data() + y * W;
    if (y == 0) {
      std::fill(wyr, wyr + W, 0.0f);
    } else {
      absdiff_bytes(rb, rb - 3 * W, 3 * W, ad);
      for (std::size_t x = 0; x < W; ++x) {
        const std::uint8_t* e = ad + 3 * x;
        wyr[x] = lut[std::size_t{e[0]} + e[1] + e[2]];
      }
    }
  }
  float* A = s.ha.data();
  float* M = s.hm.data();
  // Iteration `it` is a horizontal pass over every row, then a vertical forward pass (row y from
  // y - 1, top down), then a vertical backward pass (row y from y + 1, bottom up). Each row
  // depends only on its own state and its neighbour row's, so the passes are interleaved by
  // blocks of kLanes rows while those rows are in cache: going down, block b's horizontal pass
  // then its vertical forward rows; going up, block b's vertical backward rows, then the next
  // iteration's horizontal pass of block b + 1 (no longer read by the backward pass). Every
  // value goes through the same operations in the same order as pass after pass over the frame.
  auto horizontal = [&](int it, std::size_t b) {
    const std::size_t y0 = b * kLanes;
    const std::size_t rows = std::min(kLanes, H - y0);
    float* wb = wxb + b * kLanes * W;
    if (it > 0) {
      for (std::size_t i = 0; i < kLanes * W; ++i) wb[i] *= wb[i];
    }
    to_block(a + y0 * W, W, rows, A);
    to_block(m + y0 * W, W, rows, M);
    for (std::size_t x = 1; x < W; ++x) {
      float* ac = A + x * kLanes;
      float* mc = M + x * kLanes;
      const float* wc = wb + x * kLanes;
      for (std::size_t k = 0; k < kLanes; ++k) {
        ac[k] += wc[k] * (ac[k - kLanes] - ac[k]);
        mc[k] += wc[k] * (mc[k - kLanes] - mc[k]);
      }
    }
    for (std::size_t x = W - 1; x-- > 0;) {
      float* ac = A + x * kLanes;
      float* mc = M + x * kLanes;
      const float* wc = wb + (x + 1) * kLanes;
      for (std::size_t k = 0; k < kLanes; ++k) {
        ac[k] += wc[k] * (ac[k + kLanes] - ac[k]);
        mc[k] += wc[k] * (mc[k + kLanes] - mc[k]);
      }
    }
    from_block(A, W, rows, a + y0 * W);
    from_block(M, W, rows, m + y0 * W);
  };
  // Vertical forward step of row y >= 1 (its weights squared first after the first iteration;
  // the backward step of row y - 1 uses them next).
  auto forward = [&](int it, std::size_t y) {
    float* ar = a + y * W;
    float* mr = m + y * W;
    const float* ap = ar - W;
    const float* mp = mr - W;
    float* wr = s.wy.data() + y * W;
    if (it > 0) {
      for (std::size_t x = 0; x < W; ++x) wr[x] *= wr[x];
    }
    for (std::size_t x = 0; x < W; ++x) {
      ar[x] += wr[x] * (ap[x] - ar[x]);
      mr[x] += wr[x] * (mp[x] - mr[x]);
    }
  };
  auto backward = [&](std::size_t y) {
    float* ar = a + y * W;
    float* mr = m + y * W;
    const float* an = ar + W;
    const float* mn = mr + W;
    const float* wr = s.wy.data() + (y + 1) * W;
    for (std::size_t x = 0; x < W; ++x) {
      ar[x] += wr[x] * (an[x] - ar[x]);
      mr[x] += wr[x] * (mn[x] - mr[x]);
    }
  };
  for (int it = 0; it < N; ++it) {
    for (std::size_t b = 0; b < blocks; ++b) {
      if (it == 0) horizontal(it, b);  // later iterations': in the previous upward sweep
      const std::size_t y0 = b * kLanes, y1 = std::min(H, y0 + kLanes);
      for (std::size_t y = std::max<std::size_t>(y0, 1); y < y1; ++y) forward(it, y);
    }
    const bool next = it + 1 < N;
    for (std::size_t b = blocks; b-- > 0;) {
      const std::size_t y0 = b * kLanes, y1 = std::min(H - 1, y0 + kLanes);
      for (std::size_t y = y1; y-- > y0;) backward(y);
      if (next && b + 1 < blocks) horizontal(it + 1, b + 1);
    }
    if (next) horizontal(it + 1, 0);
  }
}

/// Integral images (w+1) x (h+1) of the depth (fixed point, kFixed units per metre) and of the
/// validity, in 32-bit unsigned arithmetic: a box sum taken from them is exact (wrap-around
/// cancels) as long as the box's own sum fits in 32 bits (radius up to ~100 pixels at 10 m).
constexpr double kFixed = 1e4;  // 0.1 mm
/// A depth's value in the box sums (0 where not measured): integrals, direct_box_sums and
/// ColumnBoxSums add the same values, so their box sums are equal.
/// Depths beyond 100 m (never a Kinect reading) count as 100 m, which keeps the conversion in
/// int32 range (it vectorises; a direct conversion to unsigned does not without AVX-512).
inline std::uint32_t fixed_depth(float z) {
  const float c = z > 0.0f ? std::min(z, 100.0f) : 0.0f;
  return static_cast<std::uint32_t>(
      static_cast<std::int32_t>(static_cast<double>(c) * kFixed + 0.5));
}
/// The filter's rule for measured pixels (z > 0: the guided estimate where it is within
/// smooth_k sigma_z of z, else z) on four pixels at a time from i while all four are measured;
/// returns the first pixel not written (< end). The same IEEE single operations per lane as the
/// scalar rule in DepthStage::filter, so the same bits.
UNSTACK_VECTOR_CLONES std::size_t smooth_measured(const float* d, const float* ga, const float* gm,
                                                  float smooth_k, float* res, std::size_t i,
                                                  std::size_t end) {
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps(), tiny = _mm_set1_ps(1e-6f);
  const __m128 absmask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 k = _mm_set1_ps(smooth_k);
  for (; i + 4 <= end; i += 4) {
    const __m128 z = _mm_loadu_ps(d + i);
    if (_mm_movemask_ps(_mm_cmpgt_ps(z, zero)) != 15) break;
    const __m128 wsum = _mm_loadu_ps(gm + i);
    const __m128 ok = _mm_cmpgt_ps(wsum, tiny);
    const __m128 est = _mm_and_ps(ok, _mm_div_ps(_mm_loadu_ps(ga + i), wsum));
    const __m128 dz = _mm_sub_ps(z, _mm_set1_ps(kSigmaZRef));
    const __m128 lim = _mm_mul_ps(
        k, _mm_add_ps(_mm_set1_ps(kSigmaZ0),
                      _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(kSigmaZ2), dz), dz)));
    const __m128 use = _mm_and_ps(ok, _mm_cmplt_ps(_mm_and_ps(_mm_sub_ps(est, z), absmask), lim));
    _mm_storeu_ps(res + i, _mm_or_ps(_mm_and_ps(use, est), _mm_andnot_ps(use, z)));
  }
#else
  (void)d, (void)ga, (void)gm, (void)smooth_k, (void)res;
#endif
  return i < end ? i : end;
}

void integrals(const float* depth, int w, int h, Scratch& s) {
  const auto W1 = static_cast<std::size_t>(w) + 1;
  const std::size_t n1 = W1 * (static_cast<std::size_t>(h) + 1);
  ensure(s.ia, n1);
  ensure(s.im, n1);
  std::fill(s.ia.begin(), s.ia.begin() + static_cast<std::ptrdiff_t>(W1), 0u);
  std::fill(s.im.begin(), s.im.begin() + static_cast<std::ptrdiff_t>(W1), 0u);
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
    const float* dr = depth + y * (W1 - 1);
    std::uint32_t* ia = s.ia.data() + (y + 1) * W1;
    std::uint32_t* im = s.im.data() + (y + 1) * W1;
    const std::uint32_t* pa = ia - W1;
    const std::uint32_t* pm = im - W1;
    std::uint32_t ra = 0, rm = 0;
    ia[0] = im[0] = 0;
    for (std::size_t x = 0; x < W1 - 1; ++x) {
      ra += fixed_depth(dr[x]);
      rm += dr[x] > 0.0f ? 1u : 0u;
      ia[x + 1] = pa[x + 1] + ra;
      im[x + 1] = pm[x + 1] + rm;
    }
  }
}

/// Box sums (depth in metres, valid count) of the integral images over [x-r, x+r] x [y-r, y+r]
/// clipped to the image; returns the clipped area.
int box_sums(const Scratch& s, int w, int h, int x, int y, int r, double& sa, double& sm) {
  const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
  const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
  const auto W1 = static_cast<std::size_t>(w) + 1;
  auto at = [&](const std::vector<std::uint32_t>& v, int xx, int yy) {
    return v[static_cast<std::size_t>(yy) * W1 + static_cast<std::size_t>(xx)];
  };
  const std::uint32_t ua = at(s.ia, x1, y1) - at(s.ia, x0, y1) - at(s.ia, x1, y0) + at(s.ia, x0, y0);
  const std::uint32_t um = at(s.im, x1, y1) - at(s.im, x0, y1) - at(s.im, x1, y0) + at(s.im, x0, y0);
  sa = static_cast<double>(ua) / kFixed;
  sm = static_cast<double>(um);
  return (x1 - x0) * (y1 - y0);
}

/// The same sums as box_sums taken directly over the depth (the integral images' fixed-point
/// values added in 32-bit unsigned arithmetic: equal to the integral-image difference).
int direct_box_sums(const float* depth, int w, int h, int x, int y, int r, double& sa, double& sm) {
  const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
  const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
  std::uint32_t ua = 0, um = 0;
  for (int yy = y0; yy < y1; ++yy) {
    const float* row = depth + static_cast<std::size_t>(yy) * static_cast<std::size_t>(w);
    for (int xx = x0; xx < x1; ++xx) {
      ua += fixed_depth(row[xx]);
      um += row[xx] > 0.0f ? 1u : 0u;
    }
  }
  sa = static_cast<double>(ua) / kFixed;
  sm = static_cast<double>(um);
  return (x1 - x0) * (y1 - y0);
}

/// The speckle rule's quadrant test (r <= 7) for any pixel, from bit sets: whether each of the
/// four quadrants of the (2r+1)^2 window around (x, y) (a partition of the window without its
/// centre, turning by a quarter: dx > 0 and dy >= 0, dx <= 0 and dy > 0, and their opposites)
/// holds a measured pixel. A hole on the far side of the edge of the measured data has an empty
/// quadrant, so it is never extrapolated into. Most holes that reach the rule lie along such an
/// edge, ten thousand or more in a frame with a wide unmeasured border: one bit per pixel, and
/// per row the OR over the rows each quadrant spans, make the test four bit-field reads.
class SpeckleQuadrants {
 public:
  /// The bit sets live in the thread's scratch buffers (s), reused across frames.
  SpeckleQuadrants(const float* depth, int w, int h, int r, Scratch& s)
      : w_(w), h_(h), r_(r), words_(static_cast<std::size_t>(w + 63) / 64 + 1) {
    const auto H = static_cast<std::size_t>(h);
    // Every word read later is written first (rows r .. h-r-1 only: all() is false elsewhere).
    ensure(s.valid_bits, H * words_);
    ensure(s.quadrant_bits, 4 * H * words_);
    const std::uint64_t* const bits = s.valid_bits.data();
    q_ = s.quadrant_bits.data();
    for (std::size_t y = 0; y < H; ++y) {
      const float* row = depth + y * static_cast<std::size_t>(w);
      std::uint64_t* out = s.valid_bits.data() + y * words_;
      for (std::size_t k = 0; k < words_; ++k) {
        const int x0 = static_cast<int>(k * 64);
        const int x1 = std::min(w, x0 + 64);
        std::uint64_t word = 0;
        int x = x0;
#if defined(__SSE2__)
        const __m128 zero = _mm_setzero_ps();
        for (; x + 4 <= x1; x += 4) {
          const auto m =
              static_cast<unsigned>(_mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(row + x), zero)));
          word |= static_cast<std::uint64_t>(m) << (x - x0);
        }
#endif
        for (; x < x1; ++x) word |= static_cast<std::uint64_t>(row[x] > 0.0f) << (x - x0);
        out[k] = word;
      }
    }
    // Per row and word, four ORs side by side: rows y .. y+r (dy >= 0), y+1 .. y+r, y-r .. y,
    // y-r .. y-1.
    for (int y = r; y + r < h; ++y) {
      for (std::size_t k = 0; k < words_; ++k) {
        std::uint64_t b = 0, a = 0;
        for (int dy = 1; dy <= r; ++dy) {
          b |= bits[static_cast<std::size_t>(y + dy) * words_ + k];
          a |= bits[static_cast<std::size_t>(y - dy) * words_ + k];
        }
        const std::uint64_t c = bits[static_cast<std::size_t>(y) * words_ + k];
        std::uint64_t* o = q_ + 4 * (static_cast<std::size_t>(y) * words_ + k);
        o[0] = b | c;
        o[1] = b;
        o[2] = a | c;
        o[3] = a;
      }
    }
  }
  /// False within r of the frame's border (the window would leave it).
  [[nodiscard]] bool all(int x, int y) const {
    if (x - r_ < 0 || y - r_ < 0 || x + r_ >= w_ || y + r_ >= h_) return false;
    const std::size_t row = static_cast<std::size_t>(y) * words_;
    return field(0, row, x + 1, r_) != 0 &&       // dx > 0, dy >= 0
           field(1, row, x - r_, r_ + 1) != 0 &&  // dx <= 0, dy > 0
           field(2, row, x - r_, r_) != 0 &&      // dx < 0, dy <= 0
           field(3, row, x, r_ + 1) != 0;         // dx >= 0, dy < 0
  }

 private:
  /// Bits [start, start + len) of OR j of a row (len <= 8; the spare word keeps word + 1 in the
  /// row).
  [[nodiscard]] std::uint64_t field(int j, std::size_t row, int start, int len) const {
    const auto s = static_cast<std::size_t>(start);
    const std::size_t word = row + s / 64, off = s % 64;
    const std::uint64_t* q = q_ + static_cast<std::size_t>(j);
    std::uint64_t m = q[4 * word] >> off;
    if (off != 0) m |= q[4 * (word + 1)] << (64 - off);
    return m & ((std::uint64_t{1} << len) - 1u);
  }
  int w_, h_, r_;
  std::size_t words_;
  std::uint64_t* q_ = nullptr;
};

/// The measured depths' range, sum and count over the (2r+1)^2 window around (x, y), which lies
/// inside the frame. With `quadrants`, also whether each quadrant of the window (as
/// SpeckleQuadrants: dx > 0 and dy >= 0, dx <= 0 and dy > 0, and their opposites) holds one: the
/// speckle rule's test read off the window, for the further passes, which visit few holes.
void window_stats(const float* depth, int w, int x, int y, int r, float& lo, float& hi, double& sum,
                  int& count, bool* quadrants = nullptr) {
  lo = std::numeric_limits<float>::max();
  hi = 0.0f;
  sum = 0.0;
  count = 0;
  for (int dy = -r; dy <= r; ++dy) {
    const float* p =
        depth + static_cast<std::size_t>(y + dy) * static_cast<std::size_t>(w) + (x - r);
    for (int k = 0; k <= 2 * r; ++k) {
      const float z = p[k];
      if (!(z > 0.0f)) continue;
      lo = std::min(lo, z);
      hi = std::max(hi, z);
      sum += static_cast<double>(z);
      ++count;
      if (quadrants) {
        const int dx = k - r;
        quadrants[0] = quadrants[0] || (dx > 0 && dy >= 0);
        quadrants[1] = quadrants[1] || (dx <= 0 && dy > 0);
        quadrants[2] = quadrants[2] || (dx < 0 && dy <= 0);
        quadrants[3] = quadrants[3] || (dx >= 0 && dy < 0);
      }
    }
  }
}

UNSTACK_VECTOR_CLONES void fixed_depths(const float* depth, std::size_t n, std::uint32_t* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = fixed_depth(depth[i]);
}

/// Adds (or subtracts) one row's fixed-point depths and validity to the column sums.
UNSTACK_VECTOR_CLONES void column_add(std::uint32_t* ca, std::uint32_t* cm, const std::uint32_t* fd,
                                      const float* d, std::size_t w, bool subtract) {
  if (subtract) {
    for (std::size_t x = 0; x < w; ++x) {
      ca[x] -= fd[x];
      cm[x] -= d[x] > 0.0f ? 1u : 0u;
    }
  } else {
    for (std::size_t x = 0; x < w; ++x) {
      ca[x] += fd[x];
      cm[x] += d[x] > 0.0f ? 1u : 0u;
    }
  }
}

/// The box sums of box_sums / direct_box_sums over the (2r+1)^2 window, for pixels visited in
/// raster order (the filter's fallback holes, often ten thousand at a frame's invalid borders),
/// without integral images: the window's column sums over its rows are kept for the current row
/// (moved down by the rows entering and leaving it, or recomputed after a jump), and its sum
/// along the row slides with the pixel (columns entering and leaving). Unsigned 32-bit sums of
/// the same fixed-point values: equal to the other two.
class ColumnBoxSums {
 public:
  ColumnBoxSums(const float* depth, int w, int h, int r, Scratch& s)
      : d_(depth), w_(w), h_(h), r_(r), W_(static_cast<std::size_t>(w)) {
    const std::size_t n = W_ * static_cast<std::size_t>(h);
    ensure(s.fd, n);
    ensure(s.ca, W_);
    ensure(s.cm, W_);
    fd_ = s.fd.data();
    ca_ = s.ca.data();
    cm_ = s.cm.data();
    fixed_depths(depth, n, fd_);
  }

  /// Sums at (x, y); y never decreases between calls. Returns the clipped window's area.
  int at(int x, int y, double& sa, double& sm) {
    if (y != row_) move_to_row(y);
    const int x0 = std::max(0, x - r_), x1 = std::min(w_, x + r_ + 1);
    if (x0 >= wx1_ || x1 <= wx0_) {  // no overlap with the last window: start empty at x0
      sum_a_ = sum_m_ = 0;
      wx0_ = wx1_ = x0;
    }
    for (; wx1_ < x1; ++wx1_) add_column(wx1_, true);
    for (; wx1_ > x1; --wx1_) add_column(wx1_ - 1, false);
    for (; wx0_ < x0; ++wx0_) add_column(wx0_, false);
    for (; wx0_ > x0; --wx0_) add_column(wx0_ - 1, true);
    sa = static_cast<double>(sum_a_) / kFixed;
    sm = static_cast<double>(sum_m_);
    return (x1 - x0) * (ry1_ - ry0_);
  }

 private:
  void add_column(int x, bool add) {
    const auto X = static_cast<std::size_t>(x);
    if (add) {
      sum_a_ += ca_[X];
      sum_m_ += cm_[X];
    } else {
      sum_a_ -= ca_[X];
      sum_m_ -= cm_[X];
    }
  }
  void add_row(int y, bool subtract) {
    const std::size_t o = static_cast<std::size_t>(y) * W_;
    column_add(ca_, cm_, fd_ + o, d_ + o, W_, subtract);
  }
  void move_to_row(int y) {
    const int y0 = std::max(0, y - r_), y1 = std::min(h_, y + r_ + 1);
    // Moving costs the rows entering and leaving; starting afresh, the window's rows.
    if (row_ < 0 || (y0 - ry0_) + (y1 - ry1_) >= y1 - y0) {
      std::fill(ca_, ca_ + W_, 0u);
      std::fill(cm_, cm_ + W_, 0u);
      for (int yy = y0; yy < y1; ++yy) add_row(yy, false);
    } else {
      for (int yy = ry1_; yy < y1; ++yy) add_row(yy, false);
      for (int yy = ry0_; yy < y0; ++yy) add_row(yy, true);
    }
    row_ = y;
    ry0_ = y0;
    ry1_ = y1;
    wx0_ = wx1_ = 0;  // the row sums are of the old columns: start afresh
    sum_a_ = sum_m_ = 0;
  }

  const float* d_;
  int w_, h_, r_;
  std::size_t W_;
  std::uint32_t* fd_ = nullptr;
  std::uint32_t* ca_ = nullptr;
  std::uint32_t* cm_ = nullptr;
  int row_ = -1, ry0_ = 0, ry1_ = 0;
  int wx0_ = 0, wx1_ = 0;
  std::uint32_t sum_a_ = 0, sum_m_ = 0;
};

}  // namespace

std::string to_string(DepthFilter filter) {
  switch (filter) {
    case DepthFilter::kNone:
      return "none";
    case DepthFilter::kBox:
      return "box";
    case DepthFilter::kJointBilateral:
      return "joint-bilateral";
    case DepthFilter::kGuided:
      return "guided";
    case DepthFilter::kFastGlobalSmoother:
      return "fgs";
    case DepthFilter::kDomainTransform:
      return "domain-transform";
  }
  return "?";
}

DepthFilter parse_depth_filter(const std::string& name) {
  for (DepthFilter f : {DepthFilter::kNone, DepthFilter::kBox, DepthFilter::kJointBilateral,
                        DepthFilter::kGuided, DepthFilter::kFastGlobalSmoother,
                        DepthFilter::kDomainTransform}) {
    if (to_string(f) == name) return f;
  }
  throw std::invalid_argument("unknown depth filter '" + name +
                              "' (none, box, joint-bilateral, guided, fgs, domain-transform)");
}

DepthStage::DepthStage(const Calibration& calibration, DepthStageConfig config)
    : calib_(calibration), config_(config) {
  if (config_.speckle_radius < 0 || config_.speckle_radius > 7) {
    throw ConfigError("DepthStageConfig", "speckle_radius",
                      "must be 0 (off) to 7, not " + std::to_string(config_.speckle_radius));
  }
  if (config_.speckle_passes < 1 || config_.speckle_passes > 8) {
    throw ConfigError("DepthStageConfig", "speckle_passes",
                      "must be 1 to 8, not " + std::to_string(config_.speckle_passes));
  }
  if (!(config_.speckle_sparse > 0.0 && config_.speckle_sparse <= 1.0)) {
    throw ConfigError(
        "DepthStageConfig", "speckle_sparse",
        "must be above 0 and at most 1, not " + std::to_string(config_.speckle_sparse));
  }
}

DepthImage DepthStage::filter(const DepthImage& depth, const RgbImage& rgb,
                              MaskImage* filled) const {
  const int w = depth.width(), h = depth.height();
  if (config_.filter == DepthFilter::kNone || depth.empty()) {
    if (filled) *filled = MaskImage::filled(w, h, 0);
    return depth;
  }
  Scratch& s = scratch();
  const std::size_t n = depth.size();
  const auto W = static_cast<std::size_t>(w);
  const float* d = depth.data();
  ensure(s.a, n);
  ensure(s.m, n);
  float* ga = s.a.data();  // guided sum of depth x validity
  float* gm = s.m.data();  // guided sum of validity
  for (std::size_t i = 0; i < n; ++i) {
    const bool v = d[i] > 0.0f;
    ga[i] = v ? d[i] : 0.0f;
    gm[i] = v ? 1.0f : 0.0f;
  }
  // The box filter reads integral images of (depth x validity, validity); the holes the guided
  // window cannot reach take the unguided box estimate over fill_radius from those when they
  // exist, else from direct or running column sums (below). The buffers are reserved at once all
  // the same: thread-local scratch that lives across frames (allocated lazily, it let the heap
  // top be trimmed and re-faulted on every frame).
  ensure(s.ia, (W + 1) * (static_cast<std::size_t>(h) + 1));
  ensure(s.im, (W + 1) * (static_cast<std::size_t>(h) + 1));
  ensure(s.fd, n);
  bool have_integrals = false;  // built by the box filter only

  // Normalised convolution: filter (depth x validity, validity) together, divide. Each filter is
  // linear in its source for a fixed guide, so the ratio is the guide-weighted mean over valid
  // pixels only.
  const int r = config_.radius;
  const bool guided = !rgb.empty() && rgb.width() == w && rgb.height() == h;
  DepthFilter kind = config_.filter;
  if (!guided) kind = DepthFilter::kBox;
  switch (kind) {
    case DepthFilter::kDomainTransform:
      domain_transform(rgb.data(), w, h, config_.dt_sigma_space, config_.dt_sigma_colour,
                       config_.dt_iterations, ga, gm, s);
      break;
    case DepthFilter::kJointBilateral:
    case DepthFilter::kGuided:
    case DepthFilter::kFastGlobalSmoother: {
      const cv::Mat dm(h, w, CV_32FC1, ga), mm(h, w, CV_32FC1, gm);
      cv::Mat src, out;
      cv::merge(std::vector<cv::Mat>{dm, mm, cv::Mat::zeros(h, w, CV_32F)}, src);
      cv::Mat g;
      cv::Mat(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data())).copyTo(g);
      if (kind == DepthFilter::kJointBilateral) {
        cv::Mat gf;
        g.convertTo(gf, CV_32FC3);
        cv::ximgproc::jointBilateralFilter(gf, src, out, 2 * r + 1, config_.sigma_colour,
                                           static_cast<double>(r));
      } else if (kind == DepthFilter::kGuided) {
        cv::ximgproc::guidedFilter(g, src, out, r, config_.sigma_colour * config_.sigma_colour);
      } else {
        cv::ximgproc::fastGlobalSmootherFilter(g, src, out, 8.0 * r * r, config_.sigma_colour);
      }
      for (int y = 0; y < h; ++y) {
        const auto* o = out.ptr<cv::Vec3f>(y);
        for (int x = 0; x < w; ++x) {
          ga[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] = o[x][0];
          gm[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] = o[x][1];
        }
      }
      break;
    }
    default:  // box over radius r, from the integral images
      integrals(d, w, h, s);
      have_integrals = true;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          double sa = 0, sm = 0;
          const int area = box_sums(s, w, h, x, y, r, sa, sm);
          ga[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] =
              static_cast<float>(sa / area);
          gm[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] =
              static_cast<float>(sm / area);
        }
      }
      break;
  }
  // Local spread of the valid depths over the fill window (running max and min, van Herk): a
  // hole next to two surfaces is never bridged.
  const int fr = std::max(config_.fill_radius, r);
  ensure(s.mx, n);
  ensure(s.mn, n);
  window_max_min(d, w, h, fr, s.mx.data(), s.mn.data(), s);

  std::vector<float> result(n, 0.0f);
  std::vector<std::uint8_t> fill_mask(n, 0);
  const auto smooth_k = static_cast<float>(config_.smooth_sigmas);
  const auto min_support = static_cast<float>(config_.min_support);
  const auto sp_abs = static_cast<float>(config_.spread_abs);
  const auto sp_rel = static_cast<float>(config_.spread_rel);
  // The spread test of all three fill rules: the valid depths around a hole span less than
  // spread_abs + spread_rel z^2 (a hole between two surfaces stays a hole).
  const auto narrow = [sp_abs, sp_rel](float range, float z) {
    return range < sp_abs + sp_rel * z * z;
  };
  const float* const wmax = s.mx.data();
  const float* const wmin = s.mn.data();
  float* const res = result.data();
  std::uint8_t* const fm = fill_mask.data();
  std::vector<std::uint32_t> fallback;
  std::vector<std::uint32_t> local;  // holes for the speckle rule
  const bool speckle = config_.speckle_radius > 0;
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * W;
    std::size_t scalar_until = o;  // the four pixels where the vector run stopped go one by one
    for (int x = 0; x < w; ++x) {
      std::size_t i = o + static_cast<std::size_t>(x);
      if (i >= scalar_until && d[i] > 0.0f) {
        // Runs of measured pixels four at a time (the same operations as below).
        const std::size_t j = smooth_measured(d, ga, gm, smooth_k, res, i, o + W);
        if (j == o + W) break;
        x += static_cast<int>(j - i);
        i = j;
        scalar_until = j + 4;
      }
      const float z = d[i];
      const float wsum = gm[i];
      const float est = wsum > 1e-6f ? ga[i] / wsum : 0.0f;
      if (z > 0.0f) {
        const float dz = z - kSigmaZRef;
        const float lim = smooth_k * (kSigmaZ0 + kSigmaZ2 * dz * dz);
        res[i] = (wsum > 1e-6f && std::abs(est - z) < lim) ? est : z;
      } else if (wmax[i] > 0.0f) {
        if (wsum >= min_support && est > 0.0f) {
          if (narrow(wmax[i] - wmin[i], est)) {
            res[i] = est;
            fm[i] = 1;
          } else if (speckle) {
            local.push_back(static_cast<std::uint32_t>(i));
          }
        } else {
          fallback.push_back(static_cast<std::uint32_t>(i));
        }
      }
    }
  }
  // Holes without enough guided support take the unguided box estimate over the fill window:
  // from the integral images when the box filter built them, summed directly when the holes
  // are few (often none or a few hundred), else from running column sums (ColumnBoxSums). All
  // three give the same fixed-point sums, so the same fill.
  const auto box_area = static_cast<std::size_t>(2 * fr + 1) * static_cast<std::size_t>(2 * fr + 1);
  const bool direct = !have_integrals && fallback.size() * box_area <= n;
  std::optional<ColumnBoxSums> columns;
  if (!have_integrals && !direct) columns.emplace(d, w, h, fr, s);
  for (const std::uint32_t i : fallback) {
    const int x = static_cast<int>(i % W), y = static_cast<int>(i / W);
    double sa = 0, sm = 0;
    int area = 0;
    if (have_integrals) {
      area = box_sums(s, w, h, x, y, fr, sa, sm);
    } else if (direct) {
      area = direct_box_sums(d, w, h, x, y, fr, sa, sm);
    } else {
      area = columns->at(x, y, sa, sm);
    }
    const auto fill = sm > 0.0 ? static_cast<float>(sa / sm) : 0.0f;
    if (sm >= static_cast<double>(min_support) * area && fill > 0.0f &&
        narrow(wmax[i] - wmin[i], fill)) {
      res[i] = fill;
      fm[i] = 1;
    } else if (speckle) {
      local.push_back(static_cast<std::uint32_t>(i));
    }
  }
  // Holes left in speckle (an IR-dark surface returns a scattered half of its pixels; a wider
  // window holds another surface too): filled when every quadrant of the small speckle window
  // holds a measured pixel and their depths span less than the spread limit. The value is the
  // guided estimate when it lies within their range, else their mean. The first pass reads only
  // raw depths, so the order of the holes does not matter.
  const int speckle_r = config_.speckle_radius;
  auto speckle_value = [&](std::size_t i, float lo, float hi, double sum, int count) {
    const float wsum = gm[i];
    const float est = wsum > 1e-6f ? ga[i] / wsum : 0.0f;
    return (est >= lo && est <= hi) ? est : static_cast<float>(sum / count);
  };
  std::vector<std::uint32_t> newly;  // the holes the last pass filled
  if (!local.empty()) {
    const SpeckleQuadrants quadrants(d, w, h, speckle_r, s);
    std::size_t kept = 0;
    for (const std::uint32_t i : local) {
      const int x = static_cast<int>(i % W), y = static_cast<int>(i / W);
      if (quadrants.all(x, y)) {
        float lo = 0, hi = 0;
        double sum = 0;
        int count = 0;
        window_stats(d, w, x, y, speckle_r, lo, hi, sum, count);
        const float fill = speckle_value(i, lo, hi, sum, count);
        if (narrow(hi - lo, fill)) {
          res[i] = fill;
          fm[i] = 1;
          newly.push_back(i);
          continue;
        }
      }
      local[kept++] = i;
    }
    local.resize(kept);
  }
  // Further passes (speckle_passes): the same test on the depths the pass before left, measured
  // and filled, for the holes that pass filled a pixel near (within the window) and whose window
  // is sparse in the raw depth (below speckle_sparse measured): an IR-dark surface that returned
  // a fifth of its pixels fills in as its quadrants do, and the holes of a dense surface (dark
  // print) stay as one pass left them (filled there, the false folds split boxes). Only holes
  // near a new fill can change, so a frame without speckle (the holes along an unmeasured
  // border: ten thousand or more) costs almost nothing more. The fills of a pass are written
  // after it, so within a pass the order of the holes still does not matter.
  std::vector<std::pair<std::uint32_t, float>> fills;
  std::vector<std::uint8_t>& near = s.speckle_near;
  for (int pass = 1; pass < config_.speckle_passes && !newly.empty() && !local.empty(); ++pass) {
    near.assign(n, 0);
    for (const std::uint32_t j : newly) {
      // A filled hole lies at least speckle_r inside the frame (the quadrant test).
      for (int dy = -speckle_r; dy <= speckle_r; ++dy) {
        std::uint8_t* row = near.data() + static_cast<std::ptrdiff_t>(j) + dy * w;
        std::fill(row - speckle_r, row + speckle_r + 1, std::uint8_t{1});
      }
    }
    fills.clear();
    std::size_t kept = 0;
    for (const std::uint32_t i : local) {
      const int x = static_cast<int>(i % W), y = static_cast<int>(i / W);
      // Near a new fill and inside the frame by the window's radius (the quadrant test).
      if (near[i] && x >= speckle_r && y >= speckle_r && x + speckle_r < w && y + speckle_r < h) {
        float lo = 0, hi = 0;
        double sum = 0;
        int count = 0;
        window_stats(d, w, x, y, speckle_r, lo, hi, sum, count);  // the raw depths
        const bool sparse =
            count < config_.speckle_sparse * (2 * speckle_r + 1) * (2 * speckle_r + 1);
        if (sparse) {
          bool q[4] = {false, false, false, false};
          window_stats(res, w, x, y, speckle_r, lo, hi, sum, count, q);
          if (q[0] && q[1] && q[2] && q[3]) {
            const float fill = speckle_value(i, lo, hi, sum, count);
            if (narrow(hi - lo, fill)) {
              fills.emplace_back(i, fill);
              continue;
            }
          }
        }
      }
      local[kept++] = i;
    }
    local.resize(kept);
    newly.clear();
    for (const auto& [i, fill] : fills) {
      res[i] = fill;
      fm[i] = 1;
      newly.push_back(i);
    }
  }
  if (filled) *filled = MaskImage(w, h, std::move(fill_mask));
  return DepthImage(w, h, std::move(result));
}

DepthStageResult DepthStage::process(const Frame& frame) const {
  const auto depth = registered_depth(frame, calib_);
  if (!depth) {
    throw InputError(frame.origin().file, "frame has no depth",
                     static_cast<std::int64_t>(frame.origin().index));
  }
  return process(*depth, frame.rgb() ? *frame.rgb() : RgbImage{}, frame.accel());
}

DepthStageResult DepthStage::process(const DepthImage& depth, const RgbImage& rgb,
                                     const std::optional<AccelSample>& accel) const {
  DepthStageResult r;
  r.depth = filter(depth, rgb, &r.filled);
  Intrinsics k = calib_.rgb;
  k.width = depth.width();
  k.height = depth.height();
  r.cloud = depth_to_cloud(r.depth, k);
  if (config_.compute_normals) r.normals = compute_normals(r.cloud, config_.normal_radius);
  if (config_.estimate_gravity) {
    if (accel) {
      if (auto g = gravity_from_accel(*accel)) {
        r.gravity = (calib_.R_CD * *g).normalized();
        r.gravity_source = "accelerometer";
      }
    }
  }
  // The dominant plane serves both gravity (when there is no accelerometer) and the segmenter.
  if (!r.normals.empty()) {
    r.plane = dominant_plane(r.cloud, r.normals);
    if (config_.estimate_gravity && !r.gravity && r.plane) {
      r.gravity = -r.plane->normal;
      r.gravity_source = "dominant-plane";
    }
  }
  return r;
}

DepthStageResult DepthStage::process_crop(const DepthImage& depth, const RgbImage& rgb, int x0,
                                          int y0) const {
  DepthStageResult r;
  r.depth = filter(depth, rgb, &r.filled);
  Intrinsics k = calib_.rgb;
  k.cx -= x0;
  k.cy -= y0;
  k.width = depth.width();
  k.height = depth.height();
  r.cloud = depth_to_cloud(r.depth, k);
  if (config_.compute_normals) r.normals = compute_normals(r.cloud, config_.normal_radius);
  return r;
}

namespace {
#if defined(__SSE2__)
/// Four consecutive Point3f (12 floats) at p as x, y, z vectors.
inline void load_xyz(const Point3f* p, __m128& X, __m128& Y, __m128& Z) {
  const float* f = reinterpret_cast<const float*>(p);
  const __m128 a0 = _mm_loadu_ps(f), a1 = _mm_loadu_ps(f + 4), a2 = _mm_loadu_ps(f + 8);
  const __m128 tx = _mm_shuffle_ps(a1, a2, _MM_SHUFFLE(1, 1, 2, 2));
  X = _mm_shuffle_ps(a0, tx, _MM_SHUFFLE(2, 0, 3, 0));
  const __m128 t1 = _mm_shuffle_ps(a0, a1, _MM_SHUFFLE(0, 0, 1, 1));
  const __m128 t2 = _mm_shuffle_ps(a1, a2, _MM_SHUFFLE(2, 2, 3, 3));
  Y = _mm_shuffle_ps(t1, t2, _MM_SHUFFLE(2, 0, 2, 0));
  const __m128 t3 = _mm_shuffle_ps(a0, a1, _MM_SHUFFLE(1, 1, 2, 2));
  Z = _mm_shuffle_ps(t3, a2, _MM_SHUFFLE(3, 0, 2, 0));
}
inline void store_xyz(float* f, __m128 X, __m128 Y, __m128 Z) {
  const __m128 o0 = _mm_shuffle_ps(_mm_shuffle_ps(X, Y, _MM_SHUFFLE(0, 0, 0, 0)),
                                   _mm_shuffle_ps(Z, X, _MM_SHUFFLE(1, 1, 0, 0)),
                                   _MM_SHUFFLE(2, 0, 2, 0));
  const __m128 o1 = _mm_shuffle_ps(_mm_shuffle_ps(Y, Z, _MM_SHUFFLE(1, 1, 1, 1)),
                                   _mm_shuffle_ps(X, Y, _MM_SHUFFLE(2, 2, 2, 2)),
                                   _MM_SHUFFLE(2, 0, 2, 0));
  const __m128 o2 = _mm_shuffle_ps(_mm_shuffle_ps(Z, X, _MM_SHUFFLE(3, 3, 2, 2)),
                                   _mm_shuffle_ps(Y, Z, _MM_SHUFFLE(3, 3, 3, 3)),
                                   _MM_SHUFFLE(2, 0, 2, 0));
  _mm_storeu_ps(f, o0);
  _mm_storeu_ps(f + 4, o1);
  _mm_storeu_ps(f + 8, o2);
}
inline __m128 blend(__m128 mask, __m128 a, __m128 b) {
  return _mm_or_ps(_mm_and_ps(mask, a), _mm_andnot_ps(mask, b));
}
/// compute_normals' per-pixel rule on the four interior pixels c[0..3] (neighbours at +-R along
/// x, +-RW along y all inside the image), written to out (12 floats; NaN where no normal).
inline void normals4(const Point3f* c, std::ptrdiff_t R, std::ptrdiff_t RW, float* out) {
  __m128 cx, cy, cz, lx, ly, lz, hx, hy, hz, ux, uy, uz, dx, dy, dz;
  load_xyz(c, cx, cy, cz);
  const __m128 zero = _mm_setzero_ps();
  const __m128 valid = _mm_cmpgt_ps(cz, zero);
  if (_mm_movemask_ps(valid) == 0) return;  // out already NaN
  load_xyz(c - R, lx, ly, lz);
  load_xyz(c + R, hx, hy, hz);
  load_xyz(c - RW, ux, uy, uz);
  load_xyz(c + RW, dx, dy, dz);
  const __m128 absmask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
  const __m128 d0 = _mm_sub_ps(cz, _mm_set1_ps(kSigmaZRef));
  // 4 * (0.0012 + 0.0019 * dz * dz) + 0.01, evaluated left to right as in normal_at.
  const __m128 lim = _mm_add_ps(
      _mm_mul_ps(_mm_set1_ps(4.0f),
                 _mm_add_ps(_mm_set1_ps(kSigmaZ0),
                            _mm_mul_ps(_mm_mul_ps(_mm_set1_ps(kSigmaZ2), d0), d0))),
      _mm_set1_ps(0.01f));
  auto near = [&](__m128 z) { return _mm_cmplt_ps(_mm_and_ps(_mm_sub_ps(z, cz), absmask), lim); };
  const __m128 cxl = near(lz), cxh = near(hz), cyl = near(uz), cyh = near(dz);
  __m128 ok = _mm_and_ps(valid, _mm_and_ps(_mm_or_ps(cxl, cxh), _mm_or_ps(cyl, cyh)));
  const __m128 tx0 = _mm_sub_ps(blend(cxh, hx, cx), blend(cxl, lx, cx));
  const __m128 tx1 = _mm_sub_ps(blend(cxh, hy, cy), blend(cxl, ly, cy));
  const __m128 tx2 = _mm_sub_ps(blend(cxh, hz, cz), blend(cxl, lz, cz));
  const __m128 ty0 = _mm_sub_ps(blend(cyh, dx, cx), blend(cyl, ux, cx));
  const __m128 ty1 = _mm_sub_ps(blend(cyh, dy, cy), blend(cyl, uy, cy));
  const __m128 ty2 = _mm_sub_ps(blend(cyh, dz, cz), blend(cyl, uz, cz));
  const __m128 nx = _mm_sub_ps(_mm_mul_ps(ty1, tx2), _mm_mul_ps(ty2, tx1));
  const __m128 ny = _mm_sub_ps(_mm_mul_ps(ty2, tx0), _mm_mul_ps(ty0, tx2));
  const __m128 nz = _mm_sub_ps(_mm_mul_ps(ty0, tx1), _mm_mul_ps(ty1, tx0));
  const __m128 len2 =
      _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, nx), _mm_mul_ps(ny, ny)), _mm_mul_ps(nz, nz));
  ok = _mm_and_ps(ok, _mm_cmpgt_ps(len2, _mm_set1_ps(1e-24f)));
  if (_mm_movemask_ps(ok) == 0) return;
  __m128 inv = _mm_div_ps(_mm_set1_ps(1.0f), _mm_sqrt_ps(len2));
  const __m128 facing =
      _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, cx), _mm_mul_ps(ny, cy)), _mm_mul_ps(nz, cz));
  const __m128 flip = _mm_and_ps(_mm_cmpgt_ps(facing, zero), _mm_set1_ps(-0.0f));
  inv = _mm_xor_ps(inv, flip);
  const __m128 nan = _mm_set1_ps(kNaN);
  store_xyz(out, blend(ok, _mm_mul_ps(nx, inv), nan), blend(ok, _mm_mul_ps(ny, inv), nan),
            blend(ok, _mm_mul_ps(nz, inv), nan));
}
#endif
#if UNSTACK_AVX2_DISPATCH
#define UNSTACK_AVX2 __attribute__((target("avx2")))
/// load_xyz of the eight Point3f at p: pixels 0-3 in the low 128-bit lane, 4-7 in the high one
/// (the same in-lane shuffles as load_xyz).
UNSTACK_AVX2 inline void load_xyz8(const Point3f* p, __m256& X, __m256& Y, __m256& Z) {
  const float* f = reinterpret_cast<const float*>(p);
  const __m256 a0 = _mm256_loadu2_m128(f + 12, f), a1 = _mm256_loadu2_m128(f + 16, f + 4);
  const __m256 a2 = _mm256_loadu2_m128(f + 20, f + 8);
  const __m256 tx = _mm256_shuffle_ps(a1, a2, _MM_SHUFFLE(1, 1, 2, 2));
  X = _mm256_shuffle_ps(a0, tx, _MM_SHUFFLE(2, 0, 3, 0));
  const __m256 t1 = _mm256_shuffle_ps(a0, a1, _MM_SHUFFLE(0, 0, 1, 1));
  const __m256 t2 = _mm256_shuffle_ps(a1, a2, _MM_SHUFFLE(2, 2, 3, 3));
  Y = _mm256_shuffle_ps(t1, t2, _MM_SHUFFLE(2, 0, 2, 0));
  const __m256 t3 = _mm256_shuffle_ps(a0, a1, _MM_SHUFFLE(1, 1, 2, 2));
  Z = _mm256_shuffle_ps(t3, a2, _MM_SHUFFLE(3, 0, 2, 0));
}
UNSTACK_AVX2 inline void store_xyz8(float* f, __m256 X, __m256 Y, __m256 Z) {
  store_xyz(f, _mm256_castps256_ps128(X), _mm256_castps256_ps128(Y), _mm256_castps256_ps128(Z));
  store_xyz(f + 12, _mm256_extractf128_ps(X, 1), _mm256_extractf128_ps(Y, 1),
            _mm256_extractf128_ps(Z, 1));
}
UNSTACK_AVX2 inline __m256 blend8(__m256 mask, __m256 a, __m256 b) {
  return _mm256_or_ps(_mm256_and_ps(mask, a), _mm256_andnot_ps(mask, b));
}
/// |z - cz| < lim (normals4's `near`).
UNSTACK_AVX2 inline __m256 near8(__m256 z, __m256 cz, __m256 absmask, __m256 lim) {
  return _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(z, cz), absmask), lim, _CMP_LT_OS);
}
/// normals4 on eight pixels: the same IEEE single operations per lane (no FMA), so the same bits.
UNSTACK_AVX2 inline void normals8(const Point3f* c, std::ptrdiff_t R, std::ptrdiff_t RW, float* out) {
  __m256 cx, cy, cz, lx, ly, lz, hx, hy, hz, ux, uy, uz, dx, dy, dz;
  load_xyz8(c, cx, cy, cz);
  const __m256 zero = _mm256_setzero_ps();
  const __m256 valid = _mm256_cmp_ps(cz, zero, _CMP_GT_OS);
  if (_mm256_movemask_ps(valid) == 0) return;  // out already NaN
  load_xyz8(c - R, lx, ly, lz);
  load_xyz8(c + R, hx, hy, hz);
  load_xyz8(c - RW, ux, uy, uz);
  load_xyz8(c + RW, dx, dy, dz);
  const __m256 absmask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const __m256 d0 = _mm256_sub_ps(cz, _mm256_set1_ps(kSigmaZRef));
  const __m256 lim = _mm256_add_ps(
      _mm256_mul_ps(_mm256_set1_ps(4.0f),
                    _mm256_add_ps(_mm256_set1_ps(kSigmaZ0),
                                  _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(kSigmaZ2), d0), d0))),
      _mm256_set1_ps(0.01f));
  const __m256 cxl = near8(lz, cz, absmask, lim), cxh = near8(hz, cz, absmask, lim);
  const __m256 cyl = near8(uz, cz, absmask, lim), cyh = near8(dz, cz, absmask, lim);
  __m256 ok = _mm256_and_ps(valid, _mm256_and_ps(_mm256_or_ps(cxl, cxh), _mm256_or_ps(cyl, cyh)));
  const __m256 tx0 = _mm256_sub_ps(blend8(cxh, hx, cx), blend8(cxl, lx, cx));
  const __m256 tx1 = _mm256_sub_ps(blend8(cxh, hy, cy), blend8(cxl, ly, cy));
  const __m256 tx2 = _mm256_sub_ps(blend8(cxh, hz, cz), blend8(cxl, lz, cz));
  const __m256 ty0 = _mm256_sub_ps(blend8(cyh, dx, cx), blend8(cyl, ux, cx));
  const __m256 ty1 = _mm256_sub_ps(blend8(cyh, dy, cy), blend8(cyl, uy, cy));
  const __m256 ty2 = _mm256_sub_ps(blend8(cyh, dz, cz), blend8(cyl, uz, cz));
  const __m256 nx = _mm256_sub_ps(_mm256_mul_ps(ty1, tx2), _mm256_mul_ps(ty2, tx1));
  const __m256 ny = _mm256_sub_ps(_mm256_mul_ps(ty2, tx0), _mm256_mul_ps(ty0, tx2));
  const __m256 nz = _mm256_sub_ps(_mm256_mul_ps(ty0, tx1), _mm256_mul_ps(ty1, tx0));
  const __m256 len2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, nx), _mm256_mul_ps(ny, ny)),
                                    _mm256_mul_ps(nz, nz));
  ok = _mm256_and_ps(ok, _mm256_cmp_ps(len2, _mm256_set1_ps(1e-24f), _CMP_GT_OS));
  if (_mm256_movemask_ps(ok) == 0) return;
  __m256 inv = _mm256_div_ps(_mm256_set1_ps(1.0f), _mm256_sqrt_ps(len2));
  const __m256 facing = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(nx, cx), _mm256_mul_ps(ny, cy)),
                                      _mm256_mul_ps(nz, cz));
  const __m256 flip =
      _mm256_and_ps(_mm256_cmp_ps(facing, zero, _CMP_GT_OS), _mm256_set1_ps(-0.0f));
  inv = _mm256_xor_ps(inv, flip);
  const __m256 nan = _mm256_set1_ps(kNaN);
  store_xyz8(out, blend8(ok, _mm256_mul_ps(nx, inv), nan), blend8(ok, _mm256_mul_ps(ny, inv), nan),
             blend8(ok, _mm256_mul_ps(nz, inv), nan));
}
/// normals8 over an interior row from x while x + 7 + R < w; returns the first pixel not done.
UNSTACK_AVX2 int normals_row8(const Point3f* row, int x, int w, std::ptrdiff_t R, std::ptrdiff_t RW,
                              Point3f* out) {
  for (; x + 7 + R < w; x += 8) normals8(row + x, R, RW, reinterpret_cast<float*>(out + x));
  return x;
}
#undef UNSTACK_AVX2
#endif
}  // namespace

namespace {
UNSTACK_VECTOR_CLONES NormalImage normals_of(const Cloud& cloud, int radius) {
  const int w = cloud.width(), h = cloud.height();
  std::vector<Point3f> n(cloud.size(), Point3f{kNaN, kNaN, kNaN});
  const Point3f* p = cloud.data();
  const auto W = static_cast<std::ptrdiff_t>(w);
  const std::ptrdiff_t R = radius, RW = radius * W;
#if UNSTACK_AVX2_DISPATCH
  static const bool avx2 = __builtin_cpu_supports("avx2");
#endif
  // One pixel: `lo`/`hi` are the neighbours along x and y (nullptr outside the image). A
  // neighbour counts when it lies on the centre's surface (|dz| < 4 sigma_z + 1 cm; NaN
  // compares false); each tangent is the central difference when both sides count, else the
  // one-sided difference that does.
  auto normal_at = [](const Point3f& c, const Point3f* xl, const Point3f* xh, const Point3f* yl,
                      const Point3f* yh, Point3f& out) {
    const float dz = c.z - kSigmaZRef;
    const float lim = 4.0f * (kSigmaZ0 + kSigmaZ2 * dz * dz) + 0.01f;
    const bool cxl = xl && std::abs(xl->z - c.z) < lim, cxh = xh && std::abs(xh->z - c.z) < lim;
    const bool cyl = yl && std::abs(yl->z - c.z) < lim, cyh = yh && std::abs(yh->z - c.z) < lim;
    if (!(cxl || cxh) || !(cyl || cyh)) return;
    const Point3f& ax = cxl ? *xl : c;
    const Point3f& bx = cxh ? *xh : c;
    const Point3f& ay = cyl ? *yl : c;
    const Point3f& by = cyh ? *yh : c;
    const float tx0 = bx.x - ax.x, tx1 = bx.y - ax.y, tx2 = bx.z - ax.z;
    const float ty0 = by.x - ay.x, ty1 = by.y - ay.y, ty2 = by.z - ay.z;
    // ty x tx
    const float nx = ty1 * tx2 - ty2 * tx1;
    const float ny = ty2 * tx0 - ty0 * tx2;
    const float nz = ty0 * tx1 - ty1 * tx0;
    const float len2 = nx * nx + ny * ny + nz * nz;
    if (!(len2 > 1e-24f)) return;
    float inv = 1.0f / std::sqrt(len2);
    if (nx * c.x + ny * c.y + nz * c.z > 0) inv = -inv;
    out = {nx * inv, ny * inv, nz * inv};
  };
  for (int y = 0; y < h; ++y) {
    const bool has_u = y - radius >= 0, has_d = y + radius < h;
    const Point3f* row = p + y * W;
    Point3f* out = n.data() + y * W;
    int x = 0;
#if defined(__SSE2__)
    // Interior rows: four pixels at a time, the same operations in the same order per lane as
    // normal_at (bit-identical results), then the scalar code for the rest of the row.
    if (has_u && has_d && radius >= 0) {
      x = radius;
#if UNSTACK_AVX2_DISPATCH
      if (avx2) x = normals_row8(row, x, w, R, RW, out);
#endif
      for (; x + 3 + radius < w; x += 4) {
        normals4(row + x, R, RW, reinterpret_cast<float*>(out + x));
      }
      for (int xs = 0; xs < radius && xs < w; ++xs) {
        const Point3f& c = row[xs];
        if (!(c.z > 0.0f)) continue;
        const Point3f* cp = row + xs;
        normal_at(c, xs - radius >= 0 ? cp - R : nullptr, xs + radius < w ? cp + R : nullptr,
                  cp - RW, cp + RW, out[xs]);
      }
    }
#endif
    for (; x < w; ++x) {
      const Point3f& c = row[x];
      if (!(c.z > 0.0f)) continue;  // NaN or no point
      const Point3f* cp = row + x;
      // Interior pixels take the branch-free path (all four neighbours exist).
      if (has_u && has_d && x >= radius && x + radius < w) {
        normal_at(c, cp - R, cp + R, cp - RW, cp + RW, out[x]);
      } else {
        normal_at(c, x - radius >= 0 ? cp - R : nullptr, x + radius < w ? cp + R : nullptr,
                  has_u ? cp - RW : nullptr, has_d ? cp + RW : nullptr, out[x]);
      }
    }
  }
  return NormalImage(w, h, std::move(n));
}
}  // namespace

NormalImage compute_normals(const Cloud& cloud, int radius) { return normals_of(cloud, radius); }

namespace {
/// Samples (x, y, z, nx, ny, nz, tolerance: seven arrays of `count` floats from `e` on) within
/// tolerance of the plane (a, b, c, off) and with normals within acos(cos_max) of it.
UNSTACK_VECTOR_CLONES std::size_t plane_score(const float* e, std::size_t count, float a, float b,
                                              float c, float off, float cos_max) {
  const float* ex = e;
  const float* ey = ex + count;
  const float* ez = ey + count;
  const float* enx = ez + count;
  const float* eny = enx + count;
  const float* enz = eny + count;
  const float* etol = enz + count;
  int n = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const float dist = a * ex[k] + b * ey[k] + c * ez[k] + off;
    const float dot = a * enx[k] + b * eny[k] + c * enz[k];
    n += static_cast<int>(std::abs(dist) < etol[k]) & static_cast<int>(dot > cos_max);
  }
  return static_cast<std::size_t>(n);
}
}  // namespace

std::optional<PlaneFit> dominant_plane(const Cloud& cloud, const NormalImage& normals) {
  // Structure of arrays with the tolerance precomputed: the candidate scoring loop vectorises.
  std::vector<float> px, py, pz, nx, ny, nz, tol;
  const std::size_t cap = cloud.size() / 16 + 1;
  for (auto* v : {&px, &py, &pz, &nx, &ny, &nz, &tol}) v->reserve(cap);
  for (int y = 0; y < cloud.height(); y += 4) {
    for (int x = 0; x < cloud.width(); x += 4) {
      const Point3f& p = cloud.at(x, y);
      const Point3f& n = normals.at(x, y);
      if (!p.valid() || !n.valid()) continue;
      px.push_back(p.x);
      py.push_back(p.y);
      pz.push_back(p.z);
      nx.push_back(n.x);
      ny.push_back(n.y);
      nz.push_back(n.z);
      tol.push_back(0.015f + 3.0f * static_cast<float>(kinect_sigma_z(p.z)));
    }
  }
  const std::size_t count_all = px.size();
  if (count_all < 100) return std::nullopt;
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, count_all - 1);
  const float cos_max = std::cos(15.0f * 3.14159265f / 180.0f);
  auto inlier = [&](const Eigen::Vector3f& n, float off, std::size_t i) {
    const float dist = n.x() * px[i] + n.y() * py[i] + n.z() * pz[i] + off;
    const float dot = n.x() * nx[i] + n.y() * ny[i] + n.z() * nz[i];
    return std::abs(dist) < tol[i] && dot > cos_max;
  };
  // Candidates are scored on every second sample (every 8th pixel in x and y), branch-free, on
  // a contiguous copy of those samples (the loop vectorises; a strided one did not).
  const std::size_t count_even = (count_all + 1) / 2;
  std::vector<float> even(7 * count_even);
  float* const ex = even.data();
  float* const ey = ex + count_even;
  float* const ez = ey + count_even;
  float* const enx = ez + count_even;
  float* const eny = enx + count_even;
  float* const enz = eny + count_even;
  float* const etol = enz + count_even;
  for (std::size_t i = 0, k = 0; i < count_all; i += 2, ++k) {
    ex[k] = px[i];
    ey[k] = py[i];
    ez[k] = pz[i];
    enx[k] = nx[i];
    eny[k] = ny[i];
    enz[k] = nz[i];
    etol[k] = tol[i];
  }
  auto score = [&](const Eigen::Vector3f& n, float off) {
    return plane_score(ex, count_even, n.x(), n.y(), n.z(), off, cos_max) * 2;
  };
  std::size_t best[2] = {0, 0};  // [0] up-facing, [1] any
  Eigen::Vector3f best_n[2];
  float best_off[2] = {0, 0};
  for (int it = 0; it < 120; ++it) {
    const std::size_t k = pick(rng);
    const Eigen::Vector3f sn(nx[k], ny[k], nz[k]);
    const float off = -(sn.x() * px[k] + sn.y() * py[k] + sn.z() * pz[k]);
    const std::size_t c = score(sn, off);
    const int slot = sn.y() < -0.3f ? 0 : 1;
    for (int q = slot; q < 2; ++q) {
      if (c > best[q]) {
        best[q] = c;
        best_n[q] = sn;
        best_off[q] = off;
      }
    }
  }
  const std::size_t min_count = count_all / 20;
  const int slot = best[0] >= min_count ? 0 : (best[1] >= min_count ? 1 : -1);
  if (slot < 0) return std::nullopt;
  // Least-squares refinement over the inliers (twice).
  Eigen::Vector3f n = best_n[slot];
  float off = best_off[slot];
  std::size_t count = 0;
  for (int round = 0; round < 2; ++round) {
    // The six distinct sums of the outer products in scalars (an Eigen 3x3 per sample cost
    // three times as much: 0.25 against 0.08 ms on OSD learn20); the same products, added in the
    // same order.
    double sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, szz = 0;
    count = 0;
    for (std::size_t i = 0; i < count_all; ++i) {
      if (!inlier(n, off, i)) continue;
      const double x = px[i], y = py[i], z = pz[i];
      sx += x;
      sy += y;
      sz += z;
      sxx += x * x;
      sxy += x * y;
      sxz += x * z;
      syy += y * y;
      syz += y * z;
      szz += z * z;
      ++count;
    }
    if (count < 3) break;
    const Eigen::Vector3d sum(sx, sy, sz);
    Eigen::Matrix3d sum_pp;
    sum_pp << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, szz;
    const Eigen::Vector3d mean = sum / static_cast<double>(count);
    const Eigen::Matrix3d cov = sum_pp / static_cast<double>(count) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d nd = es.eigenvectors().col(0);
    if (nd.dot(mean) > 0) nd = -nd;
    n = nd.cast<float>();
    off = static_cast<float>(-nd.dot(mean));
  }
  PlaneFit fit;
  fit.normal = n.cast<double>();
  fit.offset = off;
  fit.inliers = count;
  return fit;
}

std::optional<Eigen::Vector3d> gravity_from_dominant_plane(const Cloud& cloud,
                                                           const NormalImage& normals) {
  const auto plane = dominant_plane(cloud, normals);
  if (!plane) return std::nullopt;
  return -plane->normal;
}

}  // namespace unstack
