r"""Coarse-graining kernels: the Weinhart truncated Gaussian, normalised for
the cutoff actually used.

The kernel of width ``w`` (m) and cutoff ``c`` (m, default ``3 w``) is

.. math:: W(\mathbf x) = \frac{1}{V}\exp\!\left(-\frac{|\mathbf x|^2}{2w^2}\right)
          \quad\text{inside the cutoff region, 0 outside,}

with ``V`` the integral of the Gaussian over the cutoff region, so that
:math:`\int W\,dV = 1` (mass conservation):

* ``dim=1``: interval :math:`|x|<c`, :math:`V=\sqrt{2\pi}\,w\,\mathrm{erf}(c/\sqrt2 w)`;
* ``shape="sphere"`` (disc in 2D, ball in 3D), :math:`|\mathbf x|<c`:
  :math:`V_2 = 2\pi w^2(1-e^{-c^2/2w^2})`,
  :math:`V_3 = (2\pi)^{3/2}w^3[\mathrm{erf}(u) - \sqrt{2/\pi}\,(c/w)\,e^{-u^2}]`,
  :math:`u = c/\sqrt2 w`;
* ``shape="cube"``, :math:`\max_i|x_i|<c`: :math:`V = V_1^{D}`.  This is the
  seed's eq. 7.28 for D = 3 -- the seed, however, applies it with a *spherical*
  cutoff (eq. 7.27), which loses 2.1 % of the mass at ``c = 3 w``
  (``normalisation="seed"`` reproduces that, for the tests).

The 1D kernel also has its closed-form primitives, used for the exact contact
line integrals and for bin-integrated ("cell") fields:
``cdf(x)`` :math:`=\int_{-\infty}^x W`, ``cdf2(x)`` :math:`=\int_{-\infty}^x \mathrm{cdf}`.
:meth:`Gaussian.segment` is the closed-form line integral
:math:`\int_0^1 W(\mathbf d - s\,\mathbf e)\,ds` along a segment (erf form, with
the segment clipped exactly to the cutoff region).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import erf

SQRT2 = math.sqrt(2.0)
SQRT2PI = math.sqrt(2.0 * math.pi)


def gaussian_mass(w: float, c: float, dim: int, shape: str = "sphere") -> float:
    """Integral (m^dim) of ``exp(-|x|^2 / 2 w^2)`` over the cutoff region.

    Parameters
    ----------
    w : float
        Kernel width (m).
    c : float
        Cutoff (m).
    dim : {1, 2, 3}
        Dimension of the kernel.
    shape : {"sphere", "cube"}
        Cutoff region: ``|x| < c`` or ``max_i |x_i| < c``.
    """
    u = c / (SQRT2 * w)
    v1 = SQRT2PI * w * math.erf(u)
    if dim == 1 or shape == "cube":
        return v1 ** dim
    if shape != "sphere":
        raise ValueError(f"unknown cutoff shape {shape!r}: use 'sphere' or 'cube'")
    if dim == 2:
        return 2.0 * math.pi * w * w * (-math.expm1(-u * u))
    if dim == 3:
        return (2.0 * math.pi) ** 1.5 * w ** 3 * (math.erf(u) - math.sqrt(2.0 / math.pi) * (c / w)
                                                  * math.exp(-u * u))
    raise ValueError(f"dim must be 1, 2 or 3, not {dim!r}")


def seed_normalisation(w: float, c: float) -> float:
    """The seed's eq. 7.28, ``V_w = (2 pi)^{3/2} w^3 erf^3(c / (sqrt2 w))`` (m^3).

    Exact for a cubic cutoff only; see :func:`gaussian_mass`.
    """
    return (2.0 * math.pi) ** 1.5 * w ** 3 * math.erf(c / (SQRT2 * w)) ** 3


class Gaussian:
    """Truncated Gaussian kernel normalised over its cutoff region.

    Parameters
    ----------
    w : float
        Width (standard deviation), m.
    cutoff : float, optional
        Cutoff in units of ``w`` (default 3, the seed's ``c = 3 w``).
    dim : {1, 2, 3}
        Dimension of the kernel (1 for radial/slab profiles, 2 for r-z, 3 for x-y-z).
    shape : {"sphere", "cube"}
        Cutoff region (irrelevant for ``dim=1``).
    normalisation : {"exact", "seed"}
        ``"exact"``: the integral over the cutoff region actually used (mass is
        conserved); ``"seed"``: eq. 7.28 whatever the cutoff (for comparison).
    """

    def __init__(self, w: float, cutoff: float = 3.0, dim: int = 1, shape: str = "sphere",
                 normalisation: str = "exact"):
        if not w > 0:
            raise ValueError(f"kernel width must be positive, got {w!r}")
        if not cutoff > 0:
            raise ValueError(f"cutoff must be positive, got {cutoff!r}")
        self.w = float(w)
        self.c = float(cutoff) * self.w
        self.dim = int(dim)
        self.shape = "sphere" if self.dim == 1 else shape
        if normalisation == "exact":
            self.V = gaussian_mass(self.w, self.c, self.dim, self.shape)
        elif normalisation == "seed":
            if self.dim != 3:
                raise ValueError("the seed's eq. 7.28 is a 3D normalisation")
            self.V = seed_normalisation(self.w, self.c)
        else:
            raise ValueError(f"normalisation must be 'exact' or 'seed', not {normalisation!r}")
        self.normalisation = normalisation
        self._inv2w2 = 0.5 / self.w ** 2
        # 1D truncated-Gaussian CDF constants
        self._erfc_u = math.erf(self.c / (SQRT2 * self.w))

    def __repr__(self):
        return (f"Gaussian(w={self.w:g}, c={self.c:g}, dim={self.dim}, shape={self.shape!r}, "
                f"normalisation={self.normalisation!r})")

    # ---------------------------------------------------------------- 1D
    def value_1d(self, x):
        """1D kernel ``W(x)`` (1/m) -- only for ``dim=1``."""
        x = np.asarray(x, float)
        return np.where(np.abs(x) < self.c, np.exp(-x * x * self._inv2w2) / self.V, 0.0)

    def deriv_1d(self, x):
        """``dW/dx`` (1/m^2) of the 1D kernel (inside the cutoff)."""
        x = np.asarray(x, float)
        return -x / self.w ** 2 * self.value_1d(x)

    def deriv2_1d(self, x):
        """``d^2W/dx^2`` (1/m^3) of the 1D kernel (inside the cutoff)."""
        x = np.asarray(x, float)
        return (x * x / self.w ** 4 - 1.0 / self.w ** 2) * self.value_1d(x)

    def cdf(self, x):
        """``G(x) = int_{-inf}^x W`` (-): 0 below ``-c``, 1 above ``c``."""
        xc = np.clip(np.asarray(x, float), -self.c, self.c)
        return 0.5 + 0.5 * erf(xc / (SQRT2 * self.w)) / self._erfc_u

    def cdf2(self, x):
        """``H(x) = int_{-inf}^x G`` (m): 0 below ``-c``, ``x`` above ``c``."""
        x = np.asarray(x, float)
        xc = np.clip(x, -self.c, self.c)
        return _cdf2_inside(xc, self.w, self.c, self._erfc_u) + np.maximum(x - self.c, 0.0)

    # -------------------------------------------------------------- D-dim
    def value(self, dx):
        """Kernel ``W(dx)`` (1/m^dim) for offsets ``dx`` of shape ``(..., dim)``."""
        dx = np.asarray(dx, float)
        r2 = np.einsum("...i,...i->...", dx, dx)
        return np.where(self.inside(dx), np.exp(-r2 * self._inv2w2) / self.V, 0.0)

    def gradient(self, dx):
        """``dW/d(dx)`` (1/m^(dim+1)), shape ``(..., dim)``."""
        dx = np.asarray(dx, float)
        return -dx / self.w ** 2 * self.value(dx)[..., None]

    def inside(self, dx):
        """Whether offsets ``dx`` (..., dim) lie inside the cutoff region."""
        dx = np.asarray(dx, float)
        if self.shape == "cube":
            return np.all(np.abs(dx) < self.c, axis=-1)
        return np.einsum("...i,...i->...", dx, dx) < self.c * self.c

    def segment(self, d, e):
        r"""Closed-form line integral :math:`\int_0^1 W(\mathbf d - s\,\mathbf e)\,ds` (1/m^dim).

        Parameters
        ----------
        d : array (..., dim)
            Probe point minus the segment's start (m).
        e : array (..., dim)
            Segment vector, end minus start (m).

        The segment is clipped exactly to the cutoff region (a quadratic in
        ``s`` for the sphere, a slab intersection per axis for the cube) and
        the Gaussian integrated in closed form with ``erf``.  Degenerate
        segments (``|e| -> 0``) give ``W(d)``.
        """
        d = np.asarray(d, float)
        e = np.asarray(e, float)
        d, e = np.broadcast_arrays(d, e)
        ee = np.einsum("...i,...i->...", e, e)
        de = np.einsum("...i,...i->...", d, e)
        dd = np.einsum("...i,...i->...", d, d)
        tiny = ee <= (1e-12 * self.w) ** 2
        safe = np.where(tiny, 1.0, ee)
        s0 = de / safe                       # closest point of the line
        h2 = np.maximum(dd - de * s0, 0.0)   # squared distance of the line from the probe
        if self.shape == "cube":
            lo = np.zeros(ee.shape)
            hi = np.ones(ee.shape)
            for i in range(d.shape[-1]):
                di, ei = d[..., i], e[..., i]
                # |di - s ei| < c  <=>  (di - c)/ei < s < (di + c)/ei  (ei > 0)
                with np.errstate(divide="ignore", invalid="ignore"):
                    a = (di - self.c) / ei
                    b = (di + self.c) / ei
                small = np.abs(ei) < 1e-300
                lo_i = np.where(small, np.where(np.abs(di) < self.c, -np.inf, np.inf), np.minimum(a, b))
                hi_i = np.where(small, np.where(np.abs(di) < self.c, np.inf, -np.inf), np.maximum(a, b))
                lo = np.maximum(lo, lo_i)
                hi = np.minimum(hi, hi_i)
        else:
            disc = np.maximum(self.c * self.c - h2, 0.0)
            half = np.sqrt(disc / safe)
            lo = np.maximum(0.0, s0 - half)
            hi = np.minimum(1.0, s0 + half)
        ok = hi > lo
        if self.shape != "cube":
            ok &= h2 < self.c * self.c
        le = np.sqrt(safe)
        scale = SQRT2 * self.w
        val = (np.exp(-h2 * self._inv2w2) * (math.sqrt(math.pi / 2.0) * self.w / le)
               * (erf(le * (hi - s0) / scale) - erf(le * (lo - s0) / scale)))
        val = np.where(ok, val, 0.0) / self.V
        return np.where(tiny, self.value(d), val)

    # ------------------------------------------------------------ checks
    def mass_numeric(self) -> float:
        """Integral of the kernel over space by quadrature (-): 1 when the
        normalisation matches the cutoff.  Radial quadrature for the sphere,
        a product of 1D quadratures for the cube."""
        from scipy.integrate import quad
        g = lambda r: math.exp(-r * r * self._inv2w2)  # noqa: E731
        if self.dim == 1 or self.shape == "cube":
            one = quad(g, -self.c, self.c, epsabs=0, epsrel=1e-13)[0]
            return one ** self.dim / self.V
        surface = {2: lambda r: 2 * math.pi * r, 3: lambda r: 4 * math.pi * r * r}[self.dim]
        return quad(lambda r: surface(r) * g(r), 0.0, self.c, epsabs=0, epsrel=1e-13)[0] / self.V


def _cdf2_inside(x, w, c, erf_u):
    """``int_{-c}^x G`` for ``-c <= x <= c`` (closed form, m)."""
    # G(t) = (Phi(t/w) - Phi(-c/w)) / Z, Z = erf(c/(sqrt2 w));
    # int Phi(t/w) dt = t Phi(t/w) + w phi(t/w)
    def prim(t):
        return t * (0.5 + 0.5 * erf(t / (SQRT2 * w))) + w * np.exp(-0.5 * (t / w) ** 2) / SQRT2PI
    phi_lo = 0.5 - 0.5 * erf_u                     # Phi(-c/w)
    return (prim(x) - prim(-c) - phi_lo * (x + c)) / erf_u
