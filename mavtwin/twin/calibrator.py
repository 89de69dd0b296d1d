"""The twin's self-calibration during training: every slot it takes the physical UAVs'
measured rates (as reported, or as the in-process stand-ins measured them), scores its own
model against them, and every ``every`` episodes refits its channel (``model.calibration``):
the exponent and g0 by least squares, and the per-user residual map where the UAVs flew.
After each fit the virtual UAVs use the calibrated model. With ``fit`` off it only scores,
for the comparison.

The score, per episode: measured - predicted rates, mean and variance, in delta's units:
the twin's real error, beside the delta the run was given.
"""

from __future__ import annotations

import numpy as np

from mavtwin.model import channel
from mavtwin.model.calibration import ChannelFit, ResidualMap, TwinChannel, distance_db, snr_db
from mavtwin.model.scenario import Scenario

SAMPLED_WORLDS = 8
"""The worlds whose physical UAVs feed the fit each slot (beyond the MAVLink ones): their
measurements say the same about the channel, and 8 of them give 1,600 pairs a slot at K = 2."""


class Calibrator:
    def __init__(self, sc: Scenario, fit: bool = True, every: int = 1, worlds: int = SAMPLED_WORLDS) -> None:
        self.sc, self.enabled, self.every, self.worlds = sc, fit, max(1, every), worlds
        self.users, self.h, self.base = sc.user_xy(), sc.uavs.height_m, sc.channel
        self.fit = ChannelFit()
        self.map = ResidualMap(sc.users.count, sc.size_m)
        self.episodes = 0
        self._d = [0.0, 0.0, 0]  # this episode's residual sum, sum of squares, count
        self.last: dict = {}

    def observe(self, model: TwinChannel, xy: np.ndarray, measured: np.ndarray) -> None:
        """Physical UAVs at ``xy`` (E, K, 2) measured ``measured`` (E, K, N)."""
        if xy.shape[-2] == 0:
            return
        xy, r = xy[:self.worlds], measured[:self.worlds]
        links = np.arange(r.size).reshape(r.shape)  # each pair's link: the exponent is read from how far each moved
        ok = ~np.isnan(r).any(-1)  # (E, K): a UAV with no report this slot measured nothing
        if not ok.any():
            return
        if not ok.all():
            xy, r, links = xy[ok][None], r[ok][None], links[ok][None]
        d = r - model.rates_by_uav(xy, self.users, self.h)
        self._d[0] += float(d.sum())
        self._d[1] += float((d * d).sum())
        self._d[2] += d.size
        x = distance_db(channel.distance_sq_by_uav(xy, self.users, self.h), self.base.l0_m)  # (S, K, N)
        y = snr_db(r)
        n = x.shape[-1]
        self.fit.add(x, y, links)
        self.map.add(xy.reshape(-1, 2), x.reshape(-1, n), y.reshape(-1, n))

    def episode_end(self, model: TwinChannel) -> tuple[TwinChannel, dict]:
        """The model for the next episode (refitted when due), and this episode's score."""
        s, ss, n = self._d
        self._d = [0.0, 0.0, 0]
        self.episodes += 1
        mean = s / n if n else float("nan")
        row = {"twin_residual_mean": mean, "twin_residual_var": ss / n - mean * mean if n else float("nan"),
               "twin_theta": model.ch.theta, "twin_g0_db": model.ch.g0_db}
        if self.enabled and self.episodes % self.every == 0:
            ch = self.fit.solve(self.base)
            if ch is not None:
                model = TwinChannel(ch, self.map)
        self.last = row
        return model, row

    def state(self) -> dict:
        return {"fit": self.fit.state(), "map": (self.map.sy.copy(), self.map.sx.copy(), self.map.counts.copy()),
                "episodes": self.episodes}

    def load_state(self, st: dict) -> None:
        self.fit.load_state(st["fit"])
        self.map.sy, self.map.sx, self.map.counts = (np.array(a) for a in st["map"])
        self.episodes = st["episodes"]

    def model(self) -> TwinChannel:
        """The model the saved fit gives (after a resume)."""
        ch = self.fit.solve(self.base) if self.enabled else None
        return TwinChannel(ch, self.map) if ch is not None else TwinChannel(self.base)
