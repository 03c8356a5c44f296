// Run-time settings of the engine, named after the pkdgrav3 parameters they mirror.
#pragma once
#include <limits>

namespace sph {

struct Config {
  int dim = 3;                 // iSphDimension
  double box[3] = {1, 1, 1};   // dxPeriod, dyPeriod, dzPeriod (periodic, centred on 0)
  int kernel = 0;              // iKernelType
  double n_smooth = 64;        // nSmooth
  double alpha = 1.0;          // dConstAlpha
  double beta = 2.0;           // dConstBeta
  double gamma = 5.0 / 3.0;    // dConstGamma
  double eta_courant = 0.4;    // dEtaCourant
  double eta_accel = 0.2;      // dEta
  bool courant_step = true;    // bSphCourantStep
  bool accel_step = true;      // bSphAccelStep
  bool rung_limiter = true;    // bSphRungLimiter
  bool pkdgrav_steps = false;  // bSphPkdgravSteps: pkdgrav3's rung mapping and Courant signal
  int max_rung = 63;           // iMaxRung (rungs are clipped to iMaxRung - 1)
  double velocity_damper = 0;  // dVelocityDamper: e-foldings of v per base step
  bool isentropic = true;      // bGasIsentropic: evolve A = P / rho^gamma
  bool balsara = false;        // bSphBalsara
  double conductivity = 0;     // dSphConductivity (alpha_u of Price 2008)
  double ball_size_limit = std::numeric_limits<double>::infinity();  // dBallSizeLimit
  double density_tol = 1e-4;   // dSphDensityTol: |f| / nSmooth of the kernel-number condition
  int64_t max_substeps = 16384;  // iSphMaxSubsteps: a base step needing more is a fault (0: no bound)
  // bSphKeepStepStart: a copy of each base step's start (150 bytes a particle), so
  // that a fault or a stop between substeps undoes the step; without it a stop
  // request waits for the step's end and a fault leaves the state where it failed.
  bool keep_step_start = false;
  int threads = 0;             // 0: OpenMP default
  bool pin_threads = true;     // taking every core: each thread on its own core for a step (thread_placement.hpp)
  bool simd = true;            // vector kernels where the CPU has them (false: the scalar loops, for tests)
  bool lazy_drift = true;      // drift only the cells a substep reads (false: every particle, for tests)
  bool symmetric_forces = true;  // every particle active: each pair once, for both (false: each its own, for tests)
  double cell_skin = 0.25;     // drift allowed before a substep rebuilds its cells, in cell widths (0: every substep)
};

}  // namespace sph
