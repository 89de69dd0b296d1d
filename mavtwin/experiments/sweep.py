"""Independent training runs of a sweep, run in a local process pool or on a Ray cluster.

Every run trains on the in-process mixed fleet (the ``ideal`` backend: no MAVLink, so many
run at once) with one torch thread, which makes its numbers a function of its spec alone:
the same spec gives the same result in this process, a pool worker or a Ray task.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_context

from mavtwin.errors import UserError

CURVE_POINTS = 30
"""A run's learning curve has about this many points: every budget / 30 transitions."""
CURVE_BASIS = "physical"
"""What a run's ``curve`` holds: the physical space. A kept run without it is from before
the curves had one basis, and is trained again."""


@dataclass(frozen=True)
class RunSpec:
    physical: int
    """K: physical UAVs (noiseless, moved in-process)."""
    delta: float
    seed: int
    steps: int
    n_envs: int = 64
    scenario: str = "paper"
    noise_model: str = "per_pair"
    calibrate: bool = True
    """Where physical UAVs report rates: the twin refits its channel to them (DQNConfig.calibrate)."""
    preset: str = ""
    """A DQNConfig preset the run starts from ('': the config's defaults)."""
    precision: str = "fp32"
    """DQNConfig.precision: 'fp32' or 'bf16' (resolved before the spec is made, so that a run's
    key says which it was)."""
    schedule: str = ""
    """DQNConfig.physical_schedule: K over the run ('' keeps ``physical`` throughout)."""


def run_one(spec: RunSpec) -> dict:
    """Train one configuration; the physical-space figures it reached and its learning curve.

    ``curve``/``curve_steps``: the greedy policy's R in the physical space every
    ``curve_every`` transitions (``curve_basis`` says so); ``train_curve``: the training
    basis (physical UAVs in the truth, virtual ones in the twin's model), per episode, under
    its own name."""
    from mavtwin.agent.config import PRESETS
    from mavtwin.agent.dqn import DQNConfig, RunConfig, train
    from mavtwin.agent.seeds import SEED_STREAM

    kw = dict(scenario=spec.scenario, physical=spec.physical, delta=spec.delta, noise_model=spec.noise_model, seed=spec.seed,
              steps=spec.steps, n_envs=spec.n_envs, select_every=max(spec.steps // 4, spec.n_envs * 50), mavlink_worlds=0,
              calibrate=spec.calibrate, precision=spec.precision, curve_every=max(spec.n_envs, spec.steps // CURVE_POINTS),
              physical_schedule=spec.schedule)
    if spec.preset and spec.noise_model != "per_pair" and PRESETS[spec.preset].get("credit") == "marginal":
        kw["credit"] = "shared"  # noise on the reward is on the sum alone: there is no UAV's own gain to learn from
    cfg = DQNConfig.preset(spec.preset, **kw) if spec.preset else DQNConfig(**kw)
    r = train(cfg, RunConfig(threads=1))  # one process per core: a run's own pool would oversubscribe them
    bias = [(h["train_return"] - h["train_basis_return"]) / r.slots for h in r.history]
    twin = {k: r.history[-1][k] for k in ("twin_residual_var", "twin_residual_mean", "twin_theta", "twin_g0_db")
            if r.history and k in r.history[-1]}
    return {**asdict(spec), "credit": cfg.credit, "physical_return": r.physical_return, "sum_rate": r.physical_return / r.slots,
            "share_of_bound": r.share_of_bound, "seconds": r.seconds, "physical_uav_slots": r.physical_uav_slots,
            "twin_bias_per_slot": sum(bias) / len(bias) if bias else 0.0, **twin,
            "seed_stream": SEED_STREAM, "curve_basis": CURVE_BASIS, "curve": [p["physical_R"] for p in r.curve], "curve_steps": [p["step"] for p in r.curve],
            "train_curve": [h["train_basis_return"] / r.slots for h in r.history], "train_curve_steps": [h["step"] for h in r.history]}


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def run_all(specs: list[RunSpec], workers: int | None = None, ray_address: str | None = None, progress=None) -> list[dict]:
    """Results in the order of ``specs``; ``progress(i, n, result)`` sees each as it is had."""
    if ray_address is not None:
        return _run_ray(specs, ray_address, progress)
    workers = workers or default_workers()
    if workers == 1:
        out = []
        for s in specs:
            out.append(run_one(s))
            if progress:
                progress(len(out), len(specs), out[-1])
        return out
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(run_one, s): i for i, s in enumerate(specs)}
        out: list[dict | None] = [None] * len(specs)
        failed = None
        for n, f in enumerate(as_completed(futures), 1):  # each kept as it finishes: a failure loses no other run
            try:
                out[futures[f]] = f.result()
            except Exception as exc:  # noqa: BLE001 - raised below, once every other run is in
                failed = failed or exc
                continue
            if progress:
                progress(n, len(specs), out[futures[f]])
        if failed is not None:
            raise failed
        return out


def _run_ray(specs: list[RunSpec], address: str, progress) -> list[dict]:
    try:
        import ray
    except ImportError:
        raise UserError("--ray needs Ray installed: pip install 'mavtwin[ray]'") from None
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1)(run_one)
    refs = [remote.remote(s) for s in specs]
    out = []
    for ref in refs:
        out.append(ray.get(ref))
        if progress:
            progress(len(out), len(specs), out[-1])
    return out
