"""The Kelvin–Helmholtz setup of McNally, Lyra & Passy (2012, ApJS 201, 18, §2) and its
linear theory, the reference the seeded mode's growth is measured against.

In the periodic unit square (here centred on the origin: y = Y - 1/2 with McNally's Y in
[0, 1)) a dense band |y| < 1/4 moves at U2 = -0.5 through gas moving at U1 = +0.5, with
smooth interfaces of width L = 0.025. With s = |y| and for q = rho (1, 2) or v_x (0.5, -0.5):

    q(s) = q2 + qm exp((s - 1/4) / L)     (s < 1/4)        qm = (q1 - q2) / 2
           q1 - qm exp((1/4 - s) / L)     (s >= 1/4)

(continuous with its first derivative at s = 1/4), P = 2.5 everywhere, gamma 5/3, and the
seed v_y = 0.01 sin(4 pi x) (McNally's sin(4 pi X) at X = x + 1/2 is the same function).

The seeded mode's amplitude (McNally's eqs. 6-9) weighs v_y by exp(-4 pi | |y| - 1/4 |),
the decay of a k = 4 pi mode away from its interface:
M = 2 |sum V_i v_y,i exp(i k x_i) E_i| / sum V_i E_i, 0.01 at t = 0.

The reference is the exact linear evolution of that seed (``linear_amplitude``): the
compressible, inviscid equations linearised about the band, a perturbation
exp(i (k x - omega t)) with k = 4 pi, discretised spectrally in y (Fourier collocation on 128
heights: M(t) within 0.1 % of 256's to t = 1.5) and integrated exactly through the
eigenmodes. The seed is no eigenmode: M first dips to 0.0082 (t ~ 0.3), then grows at the
fastest mode's rate ``growth_rate``: 2.832 for the standard setup on 256 and 512 heights
(2.828 on 128; the mode of the other parity 2.807). It holds while the mode is small; at M ~ 0.05
(t ~ 1) the rolls start to turn over and the run leaves linear theory.
"""
from __future__ import annotations

import functools
import math

import numpy as np

RHO1, RHO2 = 1.0, 2.0          # outside / inside the band
U1, U2 = 0.5, -0.5
WIDTH = 0.025                  # McNally's L
PRESSURE = 2.5
GAMMA = 5.0 / 3.0
SEED = 0.01                    # v_y amplitude
K = 4.0 * math.pi              # the seeded wave number (two wavelengths in the box)
STANDARD = {"rho1": RHO1, "rho2": RHO2, "u1": U1, "u2": U2, "width": WIDTH, "P0": PRESSURE, "gamma": GAMMA,
            "seed": SEED}
LINEAR_POINTS = 128


def smooth_band(y, q1: float, q2: float, width: float = WIDTH) -> np.ndarray:
    """McNally's profile of q at heights ``y`` (periodic in the unit box centred on 0)."""
    s = np.abs(np.mod(np.asarray(y, dtype=float) + 0.5, 1.0) - 0.5)
    qm = 0.5 * (q1 - q2)
    inner = np.exp(np.minimum(s - 0.25, 0.0) / width)
    outer = np.exp(np.minimum(0.25 - s, 0.0) / width)
    return np.where(s < 0.25, q2 + qm * inner, q1 - qm * outer)


def density(y, setup: dict = STANDARD) -> np.ndarray:
    return smooth_band(y, setup["rho1"], setup["rho2"], setup["width"])


def shear_velocity(y, setup: dict = STANDARD) -> np.ndarray:
    return smooth_band(y, setup["u1"], setup["u2"], setup["width"])


def velocity(pos, setup: dict = STANDARD) -> np.ndarray:
    """(v_x, v_y) at 2D positions: the band's shear and the seed."""
    pos = np.asarray(pos, dtype=float)
    return np.column_stack([shear_velocity(pos[:, 1], setup), setup["seed"] * np.sin(K * pos[:, 0])])


def mode_weight(y) -> np.ndarray:
    """exp(-4 pi | |y| - 1/4 |): McNally's weight of the mode at each interface."""
    s = np.abs(np.mod(np.asarray(y, dtype=float) + 0.5, 1.0) - 0.5)
    return np.exp(-K * np.abs(s - 0.25))


def mode_amplitude(pos, vy, volume) -> float:
    """M = 2 |sum V v_y e^{i k x} E| / sum V E (McNally's eqs. 6-9)."""
    pos = np.asarray(pos, dtype=float)
    w = np.asarray(volume, dtype=float) * mode_weight(pos[:, 1])
    return float(2.0 * abs(np.sum(w * np.asarray(vy, dtype=float) * np.exp(1j * K * pos[:, 0]))) / np.sum(w))


def _derivative_matrix(n: int) -> np.ndarray:
    """Fourier collocation d/dY on n points of the periodic unit interval."""
    j = np.arange(1, n)
    column = np.zeros(n)
    column[1:] = 0.5 * (-1.0) ** j / np.tan(j * math.pi / n)
    index = np.arange(n)
    return 2.0 * math.pi * column[(index[:, None] - index[None, :]) % n]


def linear_operator(setup: dict = STANDARD, n: int = LINEAR_POINTS):
    """(y, A): the linearised equations as omega X = A X for X = (u, v, p) on n heights.

    With Omega-free form, for a perturbation ~ exp(i (k x - omega t)) about rho(y), U(y), P:
    omega u = k U u - i U' v + k p / rho;  omega v = k U v - i p' / rho;
    omega p = k U p + gamma P (k u - i v').
    """
    y = np.arange(n) / n - 0.5
    rho, U = density(y, setup), shear_velocity(y, setup)
    D = _derivative_matrix(n)
    gP = setup["gamma"] * setup["P0"]
    kU = np.diag(K * U)
    zero = np.zeros((n, n))
    A = np.block([[kU, -1j * np.diag(D @ U), np.diag(K / rho)],
                  [zero, kU, -1j * D / rho[:, None]],
                  [gP * K * np.eye(n), -1j * gP * D, kU]])
    return y, A


def _key(setup: dict) -> tuple:
    return tuple(float(setup[k]) for k in ("rho1", "rho2", "u1", "u2", "width", "P0", "gamma", "seed"))


@functools.lru_cache(maxsize=8)
def _modes(key: tuple, n: int):
    setup = dict(zip(("rho1", "rho2", "u1", "u2", "width", "P0", "gamma", "seed"), key))
    y, A = linear_operator(setup, n)
    omega, vectors = np.linalg.eig(A)
    seed = np.zeros(3 * n, dtype=complex)
    seed[n:2 * n] = -1j * setup["seed"]          # v_y = Re(-i a e^{ikx}) = a sin(kx)
    return y, omega, vectors, np.linalg.solve(vectors, seed)


def growth_rate(setup: dict = STANDARD, n: int = LINEAR_POINTS) -> float:
    """The fastest linear growth rate, max Im(omega)."""
    return float(np.max(_modes(_key(setup), n)[1].imag))


def linear_amplitude(t, setup: dict = STANDARD, n: int = LINEAR_POINTS) -> np.ndarray:
    """M(t) of the seed evolved by linear theory (the reference curve)."""
    y, omega, vectors, coeffs = _modes(_key(setup), n)
    weight = mode_weight(y)
    times = np.atleast_1d(np.asarray(t, dtype=float))
    vy = vectors[n:2 * n] @ (coeffs[:, None] * np.exp(-1j * omega[:, None] * times[None, :]))
    out = 2.0 * np.abs(weight @ vy) / (2.0 * weight.sum())
    return out if np.ndim(t) else out[0]


def setup_of(scene: dict) -> dict:
    """The scene's setup (its sidecar keys), the standard one's keys filling any it lacks."""
    return {k: float(scene.get(k, v)) for k, v in STANDARD.items()}
