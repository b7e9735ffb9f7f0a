"""Spectral helpers: Mitsuba's blackbody, Sellmeier glasses, wavelength bands, tabulated spectra.

Nothing here needs Mitsuba; the formulas and constants are those of docs/conventions.md §3.2–3.4 and §6.4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Mitsuba's wavelength range (MI_CIE_MIN, MI_CIE_MAX), nm.
LAMBDA_MIN = 360.0
LAMBDA_MAX = 830.0

# Mitsuba's blackbody constants (src/spectra/blackbody.cpp, 3.9.1).
C_LIGHT = 2.99792458e8
H_PLANCK = 6.62607004e-34
K_BOLTZMANN = 1.38064852e-23

# Grid step of a tabulated scaled blackbody, nm. Piecewise-linear interpolation of Planck's law
# on this grid is within 1e-4 (relative) of the analytic value for T >= 1000 K over 360-830 nm
# (7e-5 at 1000 K, less when hotter; checked in selftest), far below any render noise.
BLACKBODY_STEP = 0.25


def blackbody(lam_nm: np.ndarray, temperature: float) -> np.ndarray:
    """Planck's law as Mitsuba's `blackbody`: W m^-2 sr^-1 nm^-1, 0 outside 360-830 nm."""
    lam = np.asarray(lam_nm, dtype=np.float64) * 1e-9
    c1 = 2.0 * H_PLANCK * C_LIGHT * C_LIGHT
    c2 = H_PLANCK * C_LIGHT / K_BOLTZMANN
    with np.errstate(over="ignore"):
        b = 1e-9 * c1 / (lam**5 * np.expm1(c2 / (lam * temperature)))
    inside = (np.asarray(lam_nm) >= LAMBDA_MIN) & (np.asarray(lam_nm) <= LAMBDA_MAX)
    return np.where(inside, b, 0.0)


def blackbody_table(temperature: float, scale: float, step: float = BLACKBODY_STEP):
    """s * B(lambda) on a regular grid over 360-830 nm: (wavelengths, values)."""
    n = int(round((LAMBDA_MAX - LAMBDA_MIN) / step)) + 1
    lam = np.linspace(LAMBDA_MIN, LAMBDA_MAX, n)
    return lam, scale * blackbody(lam, temperature)


def sellmeier(lam_nm: float, b: list[float], c: list[float]) -> float:
    """n(lambda) from n^2 = 1 + sum B_i l^2 / (l^2 - C_i), l in um, C_i in um^2."""
    l2 = (lam_nm * 1e-3) ** 2
    n2 = 1.0 + sum(bi * l2 / (l2 - ci) for bi, ci in zip(b, c))
    if not n2 > 0.0:
        raise ValueError(f"Sellmeier n^2 = {n2} <= 0 at {lam_nm} nm")
    return math.sqrt(n2)


@dataclass(frozen=True)
class Band:
    """One wavelength band [lo, hi] of a band-sum reference (see validation/README.md)."""
    index: int
    count: int
    lo: float
    hi: float

    @property
    def centre(self) -> float:
        return 0.5 * (self.lo + self.hi)


def bands(n: int, glasses: list[tuple[list[float], list[float]]] = (), uniform_share: float = 0.1) -> list[Band]:
    """n bands covering Mitsuba's 360-830 nm exactly.

    Without glasses the bands are equally wide. With the Sellmeier (B, C) of the scene's
    dispersive glasses, they are equally wide in IOR instead: the edges are equally spaced in
    the cumulative sum of |dn/dlambda| over the glasses (mixed with `uniform_share` of a uniform
    density, so that no band gets arbitrarily wide). Fixing n at the band centre then makes the
    same error |dn| <= (n(lo) - n(hi))/2 in every band (validation/README.md)."""
    if not glasses:
        edges = np.linspace(LAMBDA_MIN, LAMBDA_MAX, n + 1)
    else:
        lam = np.linspace(LAMBDA_MIN, LAMBDA_MAX, 47001)  # 0.01 nm
        dens = np.zeros_like(lam)
        for b, c in glasses:
            nl = np.array([sellmeier(x, b, c) for x in lam[::10]])
            dn = np.abs(np.gradient(nl, lam[::10]))
            dens += np.interp(lam, lam[::10], dn)
        total = np.trapezoid(dens, lam)
        dens = ((1 - uniform_share) * dens / total if total > 0 else 0.0 * dens) + uniform_share / (LAMBDA_MAX - LAMBDA_MIN)
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(lam))])
        cdf /= cdf[-1]
        edges = np.interp(np.linspace(0.0, 1.0, n + 1), cdf, lam)
        edges[0], edges[-1] = LAMBDA_MIN, LAMBDA_MAX
    return [Band(i, n, float(edges[i]), float(edges[i + 1])) for i in range(n)]


def fmt(values) -> str:
    """Numbers as Mitsuba's string lists: shortest round-trip repr, so no digit is lost."""
    return ", ".join(repr(float(v)) for v in values)


def irregular(lam, values) -> dict:
    """An exact piecewise-linear spectrum (0 outside its nodes). `irregular` rather than the
    `spectrum` pair list, because Mitsuba turns a pair list whose spacing is even to 1e-3 into a
    `regular` spectrum that moves the nodes by up to that tolerance."""
    return {"type": "irregular", "wavelengths": fmt(lam), "values": fmt(values)}


def regular(lo: float, hi: float, values) -> dict:
    return {"type": "regular", "wavelength_min": float(lo), "wavelength_max": float(hi),
            "values": fmt(values)}
