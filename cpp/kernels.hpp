// SPH kernels as pkdgrav3 writes them (SPH/SPHOptions.h): support radius
// H = fBall = 2h, q = r / H in [0, 1), W(r, H) = C_d / H^d * w(q).
// The 3D constants match pkdgrav3 (8/pi, 21/(2 pi), 495/(32 pi), 1365/(64 pi));
// the 1D and 2D ones are derived by normalising the same w(q) (exact quadrature).
#pragma once
#include <cmath>
#include <stdexcept>

namespace sph {

enum KernelType { CUBIC_SPLINE = 0, WENDLAND_C2 = 1, WENDLAND_C4 = 2, WENDLAND_C6 = 3 };

// Shape function w(q) for 0 <= q < 1 (zero beyond).
inline double kernel_w(int type, double q) {
  if (q >= 1.0) return 0.0;
  const double s = 1.0 - q;
  switch (type) {
    case CUBIC_SPLINE:
      return q < 0.5 ? 1.0 - 6.0 * q * q + 6.0 * q * q * q : 2.0 * s * s * s;
    case WENDLAND_C2: {
      const double s2 = s * s;
      return s2 * s2 * (1.0 + 4.0 * q);
    }
    case WENDLAND_C4: {
      const double s2 = s * s, s6 = s2 * s2 * s2;
      return s6 * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q);
    }
    default: {
      const double s2 = s * s, s4 = s2 * s2, s8 = s4 * s4;
      return s8 * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q);
    }
  }
}

// w(q) and dw/dq together for kernel KT, zero at q >= 1, without branches: each
// piece is computed and one picked, so loops over many q become vector code (a
// branch stops the compiler).
template <int KT>
inline void kernel_w_dw_select(double q, double& w, double& dw) {
  const double s = 1.0 - q;
  double wq, dq;
  if constexpr (KT == CUBIC_SPLINE) {
    const bool inner = q < 0.5;
    const double w_in = 1.0 - 6.0 * q * q + 6.0 * q * q * q, dw_in = 6.0 * q * (3.0 * q - 2.0);
    const double w_out = 2.0 * s * s * s, dw_out = -6.0 * s * s;
    wq = inner ? w_in : w_out;
    dq = inner ? dw_in : dw_out;
  } else if constexpr (KT == WENDLAND_C2) {
    const double s3 = s * s * s;
    wq = s3 * s * (1.0 + 4.0 * q);
    dq = -20.0 * q * s3;
  } else if constexpr (KT == WENDLAND_C4) {
    const double s2 = s * s, s5 = s2 * s2 * s;
    wq = s5 * s * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q);
    dq = -56.0 / 3.0 * q * (1.0 + 5.0 * q) * s5;
  } else {
    const double s2 = s * s, s7 = s2 * s2 * s2 * s;
    wq = s7 * s * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q);
    dq = -22.0 * q * s7 * (1.0 + 7.0 * q + 16.0 * q * q);
  }
  const bool in = q < 1.0;
  w = in ? wq : 0.0;
  dw = in ? dq : 0.0;
}

// dw/dq alone, the same way.
template <int KT>
inline double kernel_dw_select(double q) {
  const double s = 1.0 - q;
  double dq;
  if constexpr (KT == CUBIC_SPLINE) {
    dq = q < 0.5 ? 6.0 * q * (3.0 * q - 2.0) : -6.0 * s * s;
  } else if constexpr (KT == WENDLAND_C2) {
    dq = -20.0 * q * s * s * s;
  } else if constexpr (KT == WENDLAND_C4) {
    const double s2 = s * s, s5 = s2 * s2 * s;
    dq = -56.0 / 3.0 * q * (1.0 + 5.0 * q) * s5;
  } else {
    const double s2 = s * s, s7 = s2 * s2 * s2 * s;
    dq = -22.0 * q * s7 * (1.0 + 7.0 * q + 16.0 * q * q);
  }
  return q < 1.0 ? dq : 0.0;
}

// dw/dq of a kernel chosen at run time (zero at q >= 1).
inline double kernel_dw(int type, double q) {
  switch (type) {
    case CUBIC_SPLINE: return kernel_dw_select<CUBIC_SPLINE>(q);
    case WENDLAND_C2: return kernel_dw_select<WENDLAND_C2>(q);
    case WENDLAND_C4: return kernel_dw_select<WENDLAND_C4>(q);
    default: return kernel_dw_select<WENDLAND_C6>(q);
  }
}

// Normalisation C_d so that the integral of C_d/H^d w(r/H) over R^d is 1.
// Gauss-Legendre on [0,1/2] and [1/2,1] is exact for these piecewise polynomials.
inline double kernel_norm(int type, int dim) {
  static const double x[10] = {-0.9739065285171717, -0.8650633666889845, -0.6794095682990244,
                               -0.4333953941292472, -0.1488743389816312, 0.1488743389816312,
                               0.4333953941292472,  0.6794095682990244,  0.8650633666889845,
                               0.9739065285171717};
  static const double wt[10] = {0.0666713443086881, 0.1494513491505806, 0.2190863625159820,
                                0.2692667193099963, 0.2955242247147529, 0.2955242247147529,
                                0.2692667193099963, 0.2190863625159820, 0.1494513491505806,
                                0.0666713443086881};
  double integral = 0.0;
  for (int piece = 0; piece < 2; ++piece) {
    const double a = 0.5 * piece, b = a + 0.5;
    for (int k = 0; k < 10; ++k) {
      const double q = 0.5 * (b - a) * x[k] + 0.5 * (a + b);
      integral += 0.5 * (b - a) * wt[k] * kernel_w(type, q) * std::pow(q, dim - 1);
    }
  }
  // Surface of the unit sphere in d dimensions: 2, 2 pi, 4 pi.
  const double surface = dim == 1 ? 2.0 : (dim == 2 ? 2.0 * M_PI : 4.0 * M_PI);
  return 1.0 / (surface * integral);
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
  // dW/dH at fixed r: -(C/H^{d+1}) (d w + q dw/dq).
  double dWdH(double r, double H) const {
    const double q = r / H;
    return -norm * inv_pow(H) / H * (dim * kernel_w(type, q) + q * kernel_dw(type, q));
  }
};

}  // namespace sph
