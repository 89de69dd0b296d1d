"""Load what ``mavtwin reproduce`` fitted: the surrogate, G and the measured costs."""

from __future__ import annotations

from pathlib import Path

import torch

from mavtwin.errors import UserError
from mavtwin.model.costs import MeasuredCosts, Weights
from mavtwin.planner.g_net import GNet
from mavtwin.planner.surrogate import Surrogate


def load_planner(folder: Path) -> tuple[Surrogate, GNet, MeasuredCosts]:
    sf, gf = folder / "surrogate.json", folder / "g.pt"
    if not sf.exists() or not gf.exists():
        raise UserError(f"{folder} holds no fitted planner (surrogate.json, g.pt): run 'mavtwin reproduce' first, or give --fit")
    sur = Surrogate.load(sf)
    saved = torch.load(gf, map_location="cpu", weights_only=False)
    g = GNet(Weights(**saved["ref"]), sur)
    g.load_state_dict(saved["state"])
    mc = saved["measured_costs"]
    if "kbyte_per_uav_slot" not in mc:
        raise UserError(f"{folder} was fitted with costs per UAV and training run, not per UAV-slot: run 'mavtwin reproduce' again")
    return sur, g, MeasuredCosts(**mc)
