// SPH kernels as pkdgrav3 writes them (SPH/SPHOptions.h): support radius
// H = fBall = 2h, q = r / H in [0, 1), W(r, H) = C_d / H^d * w(q).
// The 3D constants match pkdgrav3 (8/pi, 21/(2 pi), 495/(32 pi), 1365/(64 pi));
// the 1D and 2D ones are derived by normalising the same w(q) (exact quadrature).
#pragma once
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "simd/lanes.hpp"

namespace sph {

enum KernelType { CUBIC_SPLINE = 0, WENDLAND_C2 = 1, WENDLAND_C4 = 2, WENDLAND_C6 = 3 };

// The shape function w(q) and dw/dq of kernel KT at q >= 0, zero at q >= 1: the
// one definition of each kernel, on any lane type T (simd/lanes.hpp) and so the
// same bits in the scalar, the lane and the AVX-512 loops. No branches: each
// piece is computed and one selected, so loops over many q become vector code;
// where only dw is used (kernel_dw), the compiler drops the rest.
template <int KT, typename T>
inline void kernel_w_dw(T q, T& w, T& dw) {
  const T s = 1.0 - q;
  T wq, dq;
  if constexpr (KT == CUBIC_SPLINE) {
    const auto inner = q < 0.5;
    const T w_in = 1.0 - 6.0 * q * q + 6.0 * q * q * q, dw_in = 6.0 * q * (3.0 * q - 2.0);
    const T w_out = 2.0 * s * s * s, dw_out = -6.0 * s * s;
    wq = select(inner, w_in, w_out);
    dq = select(inner, dw_in, dw_out);
  } else if constexpr (KT == WENDLAND_C2) {
    const T s3 = s * s * s;
    wq = s3 * s * (1.0 + 4.0 * q);
    dq = -20.0 * q * s3;
  } else if constexpr (KT == WENDLAND_C4) {
    const T s2 = s * s, s5 = s2 * s2 * s;
    wq = s5 * s * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q);
    dq = -56.0 / 3.0 * q * (1.0 + 5.0 * q) * s5;
  } else {
    const T s2 = s * s, s7 = s2 * s2 * s2 * s;
    wq = s7 * s * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q);
    dq = -22.0 * q * s7 * (1.0 + 7.0 * q + 16.0 * q * q);
  }
  const auto in = q < 1.0;
  w = select(in, wq, T(0.0));
  dw = select(in, dq, T(0.0));
}

// dw/dq alone (the force loops). For the Wendland C2 kernel, -20 q s^3 is
// multiplied from the left here and as -20 q (s^3) in kernel_w_dw (the density
// loops): the two roundings the loops' results carry; one for both would change
// their last bits.
template <int KT, typename T>
inline T kernel_dw(T q) {
  if constexpr (KT == WENDLAND_C2) {
    const T s = 1.0 - q;
    return select(q < 1.0, -20.0 * q * s * s * s, T(0.0));
  } else {
    T w, dw;
    kernel_w_dw<KT>(q, w, dw);
    return dw;
  }
}

// q = r / H where `in` (r^2 < H^2), else 1: where w and dw/dq are 0.
template <typename T, typename Mask>
inline T kernel_q(Mask in, T r, T iH) {
  return select(in, r * iH, T(1.0));
}

// d w + q dw/dq: -(H^(d+1) / C_d) dW/dH at fixed r, the grad-h term's summand.
template <typename T>
inline T kernel_dH_term(double dim, T q, T w, T dw) {
  return dim * w + q * dw;
}

// fn(std::integral_constant<int, KT>) for the kernel type chosen at run time:
// the kernel a constant in every loop fn runs.
template <typename Fn>
inline decltype(auto) with_kernel_type(int type, Fn&& fn) {
  switch (type) {
    case CUBIC_SPLINE: return fn(std::integral_constant<int, CUBIC_SPLINE>{});
    case WENDLAND_C2: return fn(std::integral_constant<int, WENDLAND_C2>{});
    case WENDLAND_C4: return fn(std::integral_constant<int, WENDLAND_C4>{});
    default: return fn(std::integral_constant<int, WENDLAND_C6>{});
  }
}

// w(q) and dw/dq of a kernel chosen at run time.
inline double kernel_w(int type, double q) {
  return with_kernel_type(type, [&](auto kt) {
    double w, dw;
    kernel_w_dw<decltype(kt)::value>(q, w, dw);
    return w;
  });
}
inline double kernel_dw(int type, double q) {
  return with_kernel_type(type, [&](auto kt) { return kernel_dw<decltype(kt)::value>(q); });
}

// Normalisation C_d so that the integral of C_d/H^d w(r/H) over R^d is 1, by
// kernel and dimension: 1 / (surface of the unit sphere x the integral of w(q)
// q^(d-1) over [0, 1]), from Gauss-Legendre quadrature (10 points on [0, 1/2]
// and on [1/2, 1], exact for these polynomials) of w factored as (s^2)^2 (1 + 4q),
// (s^2)^3 (...), (s^4)^2 (...). Stored to the bit, not recomputed here: a
// quadrature's last bit follows the factoring of w, which the loops choose for
// their own reasons (tests/test_engine.py integrates w again).
inline double kernel_norm(int type, int dim) {
  static constexpr double NORM[4][3] = {
      {0x1.5555555555555p+0, 0x1.d1a452f204304p+0, 0x1.45f306dc9c883p+1},  // cubic: 4/3, 40/(7 pi), 8/pi
      {0x1.8000000000000p+0, 0x1.1d34a60108f73p+1, 0x1.abcef9018d72bp+1},  // Wendland C2: 3/2, 7/pi, 21/(2 pi)
      {0x1.b000000000000p+0, 0x1.6eb167b830194p+1, 0x1.3b2075224955bp+2},  // C4: 27/16, 9/pi, 495/(32 pi)
      {0x1.dfffffffffffep+0, 0x1.c600374590e26p+1, 0x1.b27e34e593a8ap+2},  // C6: 15/8, 78/(7 pi), 1365/(64 pi)
  };
  if (type < 0 || type > 3 || dim < 1 || dim > 3)
    throw std::invalid_argument("kernel_norm: type must be 0-3 and dim 1-3");
  return NORM[type][dim - 1];
}

// Volume of the d-ball of radius H: 2H, pi H^2, 4/3 pi H^3 (the kernel-number condition).
inline double ball_volume(int dim, double H) {
  return dim == 1 ? 2.0 * H : (dim == 2 ? M_PI * H * H : 4.0 / 3.0 * M_PI * H * H * H);
}

// A kernel bound to a type and a dimension.
struct Kernel {
  int type = CUBIC_SPLINE;
  int dim = 3;
  double norm = 0.0;

  Kernel() = default;
  Kernel(int type_, int dim_) : type(type_), dim(dim_) {
    if (type < 0 || type > 3) throw std::invalid_argument("iKernelType must be 0, 1, 2 or 3");
    if (dim < 1 || dim > 3) throw std::invalid_argument("dimension must be 1, 2 or 3");
    norm = kernel_norm(type, dim);
  }
  double inv_pow(double H) const {  // 1 / H^d
    const double i = 1.0 / H;
    return dim == 1 ? i : (dim == 2 ? i * i : i * i * i);
  }
  double W(double r, double H) const { return norm * inv_pow(H) * kernel_w(type, r / H); }
  // dW/dr (a scalar; the gradient is dW/dr * r_vec / r).
  double dWdr(double r, double H) const {
    return norm * inv_pow(H) / H * kernel_dw(type, r / H);
  }
};

}  // namespace sph
