"""The twin calibrates its channel from what its physical UAVs measured (pure).

Eq.1 is linear in decibels: 10 log10(2^r - 1) = snr0_dB - theta * 10 log10(L / L0), so a
line through the measured (distance, rate) pairs gives the exponent and g0 (``ChannelFit``,
robust least squares on a bounded sample). Log-normal shadowing is zero-mean in dB, so the
line is unbiased under it. What is left is where the
world departs by place (shadowing, blockers, a user's own gain): ``ResidualMap`` keeps, per
user, the mean dB residual in cells over the area where the physical UAVs have flown, shrunk
toward 0 where it saw little, and the calibrated model adds it (``TwinChannel``).

The twin's error in delta's units is the variance of measured - predicted rates
(bit/s/Hz)^2 (``residual_stats``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mavtwin.model import channel
from mavtwin.model.scenario import Channel

MIN_SNR = 1e-9  # a rate of 0 has no dB: floor its SNR


def snr_db(rates: np.ndarray) -> np.ndarray:
    """The SNR (dB) a rate in bit/s/Hz means under eq.1: 10 log10(2^r - 1)."""
    return 10.0 * np.log10(np.maximum(np.expm1(np.asarray(rates) * np.log(2.0)), MIN_SNR))


def distance_db(l2: np.ndarray, l0_m: float) -> np.ndarray:
    """10 log10(L / L0), from L^2."""
    return 5.0 * np.log10(l2 / (l0_m * l0_m))


PRIOR_SD = 0.5
"""How far the exponent may be from the model's before the flights must show it: the prior's
standard deviation on theta. Path-loss exponents lie between about 2 and 4."""
IDENTIFIABLE = 0.9
"""The exponent is the flights' (not the model's) where their share of it is at least this:
UAVs hovering within a metre of their placements give about half (1 dB of noise per sample)."""


def shrink(slope: float, precision: float, prior: float, prior_sd: float = PRIOR_SD) -> tuple[float, float]:
    """The data's slope, of ``precision`` (the inverse of its variance: the within-user sum of
    squares of x over the residual variance), pulled toward ``prior`` of standard deviation
    ``prior_sd`` as a normal prior would; returns (slope, the data's share of it)."""
    lam = 1.0 / prior_sd ** 2
    share = precision / (precision + lam)
    return share * slope + (1.0 - share) * prior, share


@dataclass
class ChannelFit:
    """The line y = a - theta * x (x: distance dB, y: SNR dB) through what was measured,
    fitted robustly (Huber's loss, by iteratively reweighted least squares) on a uniform
    sample of at most ``capacity`` pairs (reservoir sampling: bounded memory and time over any
    run; 50,000 pairs pin the exponent to about 0.01 under 10 dB of independent shadowing).
    Why robust: a blocked link is a 20 dB outlier, mostly on long links, and plain least
    squares reads it as a steeper exponent (measured: 5.6 for the true 2.0 in paper-urban);
    shadowing alone is symmetric in dB, where Huber's line is least squares' line.

    The slope is read from each link's own spread of distances (a link: one vehicle to one
    user; its pairs less their means), so the offset of a link that never moved (a building
    between a hovering UAV and a user) is not taken for distance, and shrunk toward the model's
    exponent by how little that spread says (``shrink``): UAVs that hover near one point see
    each user at one distance, so the exponent stays the model's and g0 alone is fitted.
    ``share`` says how much of the exponent the flights decided."""

    capacity: int = 50_000
    seed: int = 0
    seen: int = 0

    def __post_init__(self) -> None:
        self.x = np.empty(0)
        self.y = np.empty(0)
        self.u = np.empty(0, dtype=np.int64)
        self.share = float("nan")
        self._rng = np.random.default_rng(self.seed)

    def add(self, x: np.ndarray, y: np.ndarray, groups: np.ndarray | None = None) -> None:
        """Pairs (x, y), each of link ``groups`` (one vehicle's to one user; the same shape as
        x, or broadcast to it; None: all one link)."""
        u = np.zeros(np.size(x), dtype=np.int64) if groups is None else np.ravel(np.broadcast_to(groups, np.shape(x))).astype(np.int64)
        x, y = np.ravel(x).astype(float), np.ravel(y).astype(float)
        room = self.capacity - len(self.x)
        if room > 0:
            self.x, self.y = np.concatenate([self.x, x[:room]]), np.concatenate([self.y, y[:room]])
            self.u = np.concatenate([self.u, u[:room]])
            self.seen += min(room, len(x))
            x, y, u = x[room:], y[room:], u[room:]
        if len(x):  # each new pair takes a random place with probability capacity / seen
            idx = self.seen + np.arange(1, len(x) + 1)
            j = (self._rng.random(len(x)) * idx).astype(np.int64)
            keep = j < self.capacity
            self.x[j[keep]], self.y[j[keep]], self.u[j[keep]] = x[keep], y[keep], u[keep]
            self.seen += len(x)

    def _within(self, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        """v less its link's weighted mean."""
        n = int(self.u.max()) + 1
        mean = np.bincount(self.u, w * v, n) / np.maximum(np.bincount(self.u, w, n), 1e-300)
        return v - mean[self.u]

    def line(self, prior_theta: float | None = None, iters: int = 20, tol: float = 1e-7) -> tuple[float, float] | None:
        """(a, theta) of the Huber line, theta shrunk toward ``prior_theta`` (None: the data's
        alone) and ``share`` set; None: too few pairs, or (without a prior) no spread in distance."""
        x, y = self.x, self.y
        if len(x) < 3:
            return None
        w = np.ones_like(x)
        slope = np.inf
        for _ in range(iters):
            xd, yd = self._within(x, w), self._within(y, w)
            info = float(np.sum(w * xd * xd))
            if prior_theta is None and info < 1e-6 * len(x):
                return None
            data = float(np.sum(w * xd * yd)) / info if info > 0 else 0.0
            r = yd - data * xd
            scale = 1.4826 * float(np.median(np.abs(r - np.median(r)))) + 1e-9
            new, self.share = (data, 1.0) if prior_theta is None else shrink(data, info / scale ** 2, -prior_theta)
            if abs(new - slope) < tol:  # the weights have settled
                slope = new
                break
            slope = new
            a = np.average(y - slope * x, weights=w)
            w = np.minimum(1.0, 1.345 * scale / np.maximum(np.abs(y - a - slope * x), 1e-12))
        return float(np.average(y - slope * x, weights=w)), float(-slope)

    def solve(self, ch: Channel) -> Channel | None:
        """The channel with the fitted exponent and g0 (None: no line, or a non-positive exponent)."""
        fit = self.line(ch.theta)
        if fit is None or not fit[1] > 0:
            return None
        a, theta = fit
        offset = 10.0 * np.log10(ch.snr_at_l0) - ch.g0_db  # p / sigma^2 in dB: g0 is what the fit moves
        return replace(ch, theta=theta, g0_db=float(a - offset))

    @property
    def identifiable(self) -> bool:
        """Whether the flights, more than the model, decided the exponent."""
        return bool(self.share >= IDENTIFIABLE)

    def state(self) -> dict:
        return {"x": self.x.copy(), "y": self.y.copy(), "u": self.u.copy(), "seen": self.seen, "rng": self._rng.bit_generator.state}

    def load_state(self, st: dict) -> None:
        self.x, self.y, self.seen = np.array(st["x"]), np.array(st["y"]), int(st["seen"])
        self.u = np.array(st.get("u", np.zeros(len(self.x))), dtype=np.int64)
        self._rng.bit_generator.state = st["rng"]


@dataclass
class ResidualMap:
    """Per user and cell of ``cell_m`` over the area: the sums of the measured SNR and distance
    (dB) and their count. The mean residual of a cell against any line a - theta x is then
    (sum y - n a + theta sum x) / n, so a refit of the line never stales the map; it is
    shrunk by ``prior`` samples of 0, so a cell seen once moves the model little."""

    n_users: int
    size_m: tuple[float, float]
    cell_m: float = 10.0
    prior: float = 4.0

    def __post_init__(self) -> None:
        self.shape = tuple(int(np.ceil(s / self.cell_m)) + 1 for s in self.size_m)  # (cx, cy)
        cells = self.shape[0] * self.shape[1]
        self.sy, self.sx, self.counts = (np.zeros((self.n_users, cells)) for _ in range(3))

    def cells(self, xy: np.ndarray) -> np.ndarray:
        """Flat cell index of each UAV position (..., 2)."""
        c = np.clip(np.rint(np.asarray(xy) / self.cell_m).astype(np.intp), 0, np.array(self.shape) - 1)
        return c[..., 0] * self.shape[1] + c[..., 1]

    def add(self, xy: np.ndarray, x_db: np.ndarray, y_db: np.ndarray) -> None:
        """UAV positions (S, 2) and each user's distance and SNR there, (S, N) dB."""
        c = self.cells(xy)
        size = self.counts.shape[1]
        n = np.bincount(c, minlength=size)
        for i in range(self.n_users):  # N bincounts: cheap, and clear
            self.sy[i] += np.bincount(c, y_db[:, i], minlength=size)
            self.sx[i] += np.bincount(c, x_db[:, i], minlength=size)
            self.counts[i] += n

    def correction_db(self, xy: np.ndarray, ch: Channel) -> np.ndarray:
        """(..., M, N) the mean residual against ``ch``'s line at UAV positions (..., M, 2)."""
        c = self.cells(xy)
        a = 10.0 * np.log10(ch.snr_at_l0)
        corr = (self.sy[:, c] - self.counts[:, c] * a + ch.theta * self.sx[:, c]) / (self.counts[:, c] + self.prior)
        return np.moveaxis(corr, 0, -1)


@dataclass
class TwinChannel:
    """The twin's rate model: eq.1 with its (calibrated) channel, plus its residual map."""

    ch: Channel
    map: ResidualMap | None = None

    def rates(self, xy: np.ndarray, users: np.ndarray, height_m: float) -> np.ndarray:
        """(..., N, M) for UAVs at (..., M, 2)."""
        return np.swapaxes(self.rates_by_uav(xy, users, height_m), -1, -2)

    def rates_by_uav(self, xy: np.ndarray, users: np.ndarray, height_m: float) -> np.ndarray:
        """``rates`` laid out UAV-major, (..., M, N)."""
        l2 = channel.distance_sq_by_uav(xy, users, height_m)
        if self.map is None:
            return channel.rate_from_dist_sq(l2, self.ch)
        log_gain = np.log(self.ch.snr_at_l0) - (self.ch.theta / 2.0) * np.log(l2 / self.ch.l0_m**2)
        log_gain += (np.log(10.0) / 10.0) * self.map.correction_db(xy, self.ch)
        return np.log2(1.0 + np.exp(log_gain))


def residual_stats(measured: np.ndarray, predicted: np.ndarray) -> dict:
    """Measured - predicted rates: their mean (bias) and variance, in delta's units."""
    d = np.ravel(measured - predicted)
    return {"mean": float(d.mean()), "var": float(d.var()), "n": int(d.size)} if d.size else {"mean": float("nan"), "var": float("nan"), "n": 0}
