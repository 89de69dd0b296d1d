"""``mavtwin preflight``: each vehicle's go / no-go rows (``link.preflight``), asked over its
own link at once, within a timeout; nothing is sent that moves or modes a vehicle."""

from __future__ import annotations

import asyncio
import time

from mavtwin.errors import UserError
from mavtwin.link.preflight import Check, PreflightProbe
from mavtwin.link.udp import open_link
from mavtwin.model.scenario import Scenario
from mavtwin.twin.battery_reserve import home_reserve_j
from sim_vehicles.wire.signing import Signing, read_key


def preflight(urls: list[str], sc: Scenario, signing_key_file: str | None = None, timeout_s: float = 10.0) -> list[tuple[str, list[Check]]]:
    """(url, its checks) per vehicle."""
    key = read_key(signing_key_file) if signing_key_file else None
    reserve = home_reserve_j(sc)
    probes = [PreflightProbe(url, reserve, Signing(key, lambda: time.time_ns() // 1000) if key else None) for url in urls]
    try:
        asyncio.run(_ask(urls, probes, timeout_s))
    except OSError as exc:
        raise UserError(f"preflight: cannot open a link: {exc.strerror or exc}") from None
    return [(url, p.checks()) for url, p in zip(urls, probes)]


async def _ask(urls: list[str], probes: list[PreflightProbe], timeout_s: float) -> None:
    t0 = time.monotonic()
    links = [await open_link(url, p, time.monotonic) for url, p in zip(urls, probes)]
    try:
        while time.monotonic() - t0 < timeout_s and not all(p.complete for p in probes):
            for link in links:
                link.flush()
            await asyncio.sleep(0.05)
    finally:
        for link in links:
            link.close()


def table(results: list[tuple[str, list[Check]]]) -> str:
    """The go / no-go table, one row per check per vehicle (Markdown, readable as text)."""
    rows = ["| vehicle | check | go | detail |", "| --- | --- | --- | --- |"]
    for url, checks in results:
        rows += [f"| {url} | {c.name} | {'go' if c.go else 'NO-GO'} | {c.detail} |" for c in checks]
    return "\n".join(rows)
