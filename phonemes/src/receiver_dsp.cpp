// The receiver's numeric kernels: Goertzel banks and the non-coherent likelihood's Bessel
// term.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "receiver_impl.hpp"

namespace argonaut::phonemes::detail {

// ln I0(x), the non-coherent detector's log-likelihood kernel.
double log_bessel_i0(double x) noexcept {
  x = std::abs(x);
  if (x < 3.75) {
    const double t = (x / 3.75) * (x / 3.75);
    return std::log(
        1.0 + t * (3.5156229 +
                   t * (3.0899424 +
                        t * (1.2067492 + t * (0.2659732 + t * (0.0360768 + t * 0.0045813))))));
  }
  const double t = 3.75 / x;
  return x - 0.5 * std::log(x) +
         std::log(
             0.39894228 +
             t * (0.01328592 +
                  t * (0.00225319 +
                       t * (-0.00157565 +
                            t * (0.00916281 +
                                 t * (-0.02057706 +
                                      t * (0.02635537 + t * (-0.01647633 + t * 0.00392377))))))));
}

double log_sum_exp(double a, double b) noexcept {
  if (a < b) std::swap(a, b);
  return a + std::log1p(std::exp(b - a));
}

// Goertzel: energies |sum x[t] e^{-i w_k t}|^2 of `count` tones over the same len samples;
// coef[k] = 2 cos(w_k). One Goertzel
// recursion is a chain of dependent multiply-adds, bound by latency: run eight side by side
// so they pipeline and vectorise (robust's 64 tones x 1200 samples went from 1.5 M cycles a
// symbol to a tenth of that).
void goertzel_bank(const float* x, std::size_t len, const double* coef, std::size_t count,
                   double* energy) noexcept {
  // Four pairs of doubles: GCC's and Clang's vector extension, SSE2 registers on x86-64 (the
  // auto-vectoriser spilled the eight-lane loop to the stack).
  using Pair = double __attribute__((vector_size(16)));
  constexpr std::size_t kPairs = 4, kLanes = 2 * kPairs;
  for (std::size_t k0 = 0; k0 < count; k0 += kLanes) {
    const std::size_t lanes = std::min(kLanes, count - k0);
    Pair c[kPairs], s1[kPairs], s2[kPairs];
    for (std::size_t i = 0; i < kPairs; ++i) {
      c[i] = Pair{2 * i < lanes ? coef[k0 + 2 * i] : 0.0,
                  2 * i + 1 < lanes ? coef[k0 + 2 * i + 1] : 0.0};
      s1[i] = Pair{0.0, 0.0};
      s2[i] = Pair{0.0, 0.0};
    }
    for (std::size_t t = 0; t < len; ++t) {
      const double xt = x[t];
      const Pair xv = {xt, xt};
      for (std::size_t i = 0; i < kPairs; ++i) {
        const Pair s0 = xv + c[i] * s1[i] - s2[i];
        s2[i] = s1[i];
        s1[i] = s0;
      }
    }
    for (std::size_t i = 0; i < kPairs; ++i) {
      const Pair e = s1[i] * s1[i] + s2[i] * s2[i] - c[i] * s1[i] * s2[i];
      for (std::size_t h = 0; h < 2 && 2 * i + h < lanes; ++h) energy[k0 + 2 * i + h] = e[h];
    }
  }
}

namespace {
using Pair = double __attribute__((vector_size(16)));

// kPairs * 2 recursions side by side over contiguous windows x[i] (the ring does not wrap in
// any of them): the arithmetic of the scalar form below, lane for lane, so the energies are
// the same to the bit; only the registers differ (SSE2 pairs, no index masking per sample).
template <std::size_t kPairs>
void goertzel_pairs(const float* const* x, const double* c_lane, std::size_t len,
                    double* e_lane) noexcept {
  Pair c[kPairs], s1[kPairs], s2[kPairs];
  for (std::size_t i = 0; i < kPairs; ++i) {
    c[i] = Pair{c_lane[2 * i], c_lane[2 * i + 1]};
    s1[i] = Pair{0.0, 0.0};
    s2[i] = Pair{0.0, 0.0};
  }
  for (std::size_t t = 0; t < len; ++t) {
    for (std::size_t i = 0; i < kPairs; ++i) {
      const Pair xv = {static_cast<double>(x[2 * i][t]), static_cast<double>(x[2 * i + 1][t])};
      const Pair s0 = xv + c[i] * s1[i] - s2[i];
      s2[i] = s1[i];
      s1[i] = s0;
    }
  }
  for (std::size_t i = 0; i < kPairs; ++i) {
    const Pair e = s1[i] * s1[i] + s2[i] * s2[i] - c[i] * s1[i] * s2[i];
    e_lane[2 * i] = e[0];
    e_lane[2 * i + 1] = e[1];
  }
}
}  // namespace

// Energies of `count` tones, each over its own len samples of a power-of-two ring starting
// at start[k] (wrapping by mask): several windows of one preamble in one pass, the recursions
// side by side as in goertzel_bank. Windows that do not wrap (nearly all) are read in place
// in pairs; a group with a wrapping window takes the masked scalar loop.
void goertzel_lanes(const float* ring, std::size_t mask, const std::size_t* start,
                    const double* coef, std::size_t count, std::size_t len,
                    double* energy) noexcept {
  constexpr std::size_t kLanes = 8;
  for (std::size_t k0 = 0; k0 < count; k0 += kLanes) {
    const std::size_t lanes = std::min(kLanes, count - k0);
    bool wraps = false;
    for (std::size_t i = 0; i < lanes; ++i) wraps |= (start[k0 + i] & mask) + len > mask + 1;
    if (!wraps) {
      // Unused lanes repeat lane 0 with coefficient 0; their energies are dropped.
      const float* x[kLanes];
      double c[kLanes], e[kLanes];
      for (std::size_t i = 0; i < kLanes; ++i) {
        x[i] = ring + (start[k0 + (i < lanes ? i : 0)] & mask);
        c[i] = i < lanes ? coef[k0 + i] : 0.0;
      }
      switch ((lanes + 1) / 2) {
        case 1: goertzel_pairs<1>(x, c, len, e); break;
        case 2: goertzel_pairs<2>(x, c, len, e); break;
        case 3: goertzel_pairs<3>(x, c, len, e); break;
        default: goertzel_pairs<4>(x, c, len, e); break;
      }
      for (std::size_t i = 0; i < lanes; ++i) energy[k0 + i] = e[i];
      continue;
    }
    double c[kLanes], s1[kLanes] = {}, s2[kLanes] = {};
    std::size_t at[kLanes];
    for (std::size_t i = 0; i < kLanes; ++i) {
      c[i] = i < lanes ? coef[k0 + i] : 0.0;
      at[i] = i < lanes ? start[k0 + i] : 0;
    }
    for (std::size_t t = 0; t < len; ++t) {
      for (std::size_t i = 0; i < kLanes; ++i) {
        const double s0 = ring[(at[i] + t) & mask] + c[i] * s1[i] - s2[i];
        s2[i] = s1[i];
        s1[i] = s0;
      }
    }
    for (std::size_t i = 0; i < lanes; ++i)
      energy[k0 + i] = s1[i] * s1[i] + s2[i] * s2[i] - c[i] * s1[i] * s2[i];
  }
}

}  // namespace argonaut::phonemes::detail
