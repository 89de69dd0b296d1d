"""``sim-vehicles fit LOG``: fit a flavour's dynamics and power to a real flight, print the
residuals, and write a parameter file that ``sim-vehicles --param-file`` loads."""

from __future__ import annotations

import json
import sys
from dataclasses import asdict

from .. import param_file, response
from ..params import FLAVOUR_SPECS, ParamTable
from ..wire.cli_args import OneLineParser
from ..wire.errors import UserError
from . import dynamics, power, series

FIELDS = ("accel_xy", "accel_z", "jerk_xy", "jerk_z", "lag_s", "drag", "integral", "lag_z_s")


def bounds(px4: bool) -> dynamics.Bounds:
    """Each response field's range, from its parameter's (so a fit never writes a value the
    simulator, or the autopilot, would refuse)."""
    specs = {s.name: s for s in FLAVOUR_SPECS["px4" if px4 else "ardupilot"]}
    fixed = {"SIH_MASS": 1.0}  # the drag is fitted per kg: SIH_KDV at SIH's default mass
    lo = response.for_flavour({n: fixed.get(n, s.lo) for n, s in specs.items()}, px4)
    hi = response.for_flavour({n: fixed.get(n, s.hi) for n, s in specs.items()}, px4)
    return {f: tuple(sorted((getattr(lo, f), getattr(hi, f)))) for f in FIELDS}


def run(logs: list[str], flavour: str | None, out: str | None) -> dict:
    loaded = [series.load(log) for log in logs]
    kinds = {s.autopilot for s in loaded}
    if flavour is None and len(kinds) > 1:
        raise ValueError(f"the logs are of {' and '.join(sorted(kinds))} vehicles: fit one autopilot at a time (or say --flavour)")
    flavour = flavour or loaded[0].autopilot
    notes = [f"{s.source}: {n}" for s in loaded for n in s.notes]
    px4 = flavour == "px4"
    table = ParamTable(None, flavour)
    start = response.for_flavour(table, px4)
    timeout = table["COM_OF_LOSS_T"] if px4 else table["GUID_TIMEOUT"]
    dyn = dynamics.fit(loaded, start, bounds(px4), timeout_s=timeout, loop=px4)
    values = {k: round(v, 4) for k, v in response.as_params(dyn.response, px4).items()}
    pw = power.fit(loaded)
    if pw is not None:
        values |= {"SIM_HOVER_W": round(pw.hover_w, 2), "SIM_DRAG_W": round(pw.drag_w_per_ms2, 4), "SIM_CLIMB_W": round(pw.climb_w_per_ms, 3),
                   "SIM_ACCEL_W": round(pw.accel_w_per_ms2, 2)}
    result = {"logs": logs, "flavour": flavour, "notes": notes, "params": values,
              "dynamics": {"segments": dyn.segments, "samples": dyn.samples, "vertical_fitted": dyn.vertical_fitted,
                           "rms_velocity_xy_mps": {"defaults": round(dyn.rms_before, 4), "fitted": round(dyn.rms_after, 4)},
                           "rms_velocity_z_mps": {"defaults": round(dyn.rms_z_before, 4), "fitted": round(dyn.rms_z_after, 4)}},
              "power": asdict(pw) if pw is not None else None}
    if out:
        header = [f"sim-vehicles fit {' '.join(logs)} ({flavour})", *notes,
                  f"velocity RMS, horizontal: {dyn.rms_before:.4f} m/s with the defaults, {dyn.rms_after:.4f} fitted "
                  f"({dyn.samples} samples in {dyn.segments} runs of set-points)"]
        header.append(f"power RMS: {pw.rms_w:.1f} W over {pw.samples} samples in the air" if pw else
                      f"power: not fitted (fewer than {power.MIN_SAMPLES} battery samples with a current in the air)")
        if not dyn.vertical_fitted:
            header.append("vertical response: not fitted (no set-point asked for vertical motion); the defaults stand")
        result["param_file"] = str(param_file.write(out, values, header))
    return result


def _say(r: dict) -> str:
    d = r["dynamics"]
    lines = [f"fit of {', '.join(r['logs'])} ({r['flavour']} flavour)", *(f"  {n}" for n in r["notes"]),
             f"dynamics: {d['samples']} estimate samples in {d['segments']} runs of velocity set-points",
             f"  velocity RMS, horizontal: {d['rms_velocity_xy_mps']['defaults']:.4f} m/s with the defaults -> "
             f"{d['rms_velocity_xy_mps']['fitted']:.4f} m/s fitted",
             f"  velocity RMS, vertical: {d['rms_velocity_z_mps']['defaults']:.4f} -> {d['rms_velocity_z_mps']['fitted']:.4f} m/s"
             + ("" if d["vertical_fitted"] else " (not fitted: no set-point asked for vertical motion)")]
    p = r["power"]
    lines.append(f"power: RMS {p['rms_w']:.1f} W over {p['samples']} samples in the air" if p else
                 f"power: not fitted (fewer than {power.MIN_SAMPLES} battery samples with a current in the air; PX4 SITL's SIH reports none)")
    lines += [f"  {k} = {v:g}" for k, v in r["params"].items()]
    if r.get("param_file"):
        lines.append(f"wrote {r['param_file']}: sim-vehicles --param-file {r['param_file']}")
    return "\n".join(lines)


def build_parser() -> OneLineParser:
    p = OneLineParser(prog="sim-vehicles fit", description=__doc__.strip() + "\n\nexample:\n  sim-vehicles fit "
                      "tests/fixtures/arducopter-sitl-guided-square.tlog --out square.parm")
    p.add_argument("logs", nargs="+", metavar="LOG",
                   help="a .tlog (both directions: the set-points and the estimate) or an ArduPilot dataflash .bin; several are fitted as one")
    p.add_argument("--flavour", choices=("ardupilot", "px4"), default=None, help="the flavour to fit (default: the log's autopilot)")
    p.add_argument("--out", default=None, metavar="FILE", help="write the fitted parameters here (.parm format)")
    p.add_argument("--json", action="store_true", help="one JSON object instead of the text")
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        r = run(a.logs, a.flavour, a.out)
    except (UserError, ValueError) as exc:
        print(f"sim-vehicles fit: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(r) if a.json else _say(r))
    return 0


if __name__ == "__main__":
    sys.exit(main())
