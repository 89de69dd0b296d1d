"""radio-world: the radio world beside vehicles that are not the simulator.

One relay per vehicle: the twin talks to ``127.0.0.1:BASE+i`` (``udpout:`` on its side)
instead of to vehicle i, and the relay passes every datagram on both ways, adding vehicle
i's rate reports from its payload component (``sim_vehicles.world.payload``). For
ArduCopter SITL started with ``--serial0 udpclient:127.0.0.1:14550``::

    radio-world --world paper-shadowed --vehicles udpin:127.0.0.1:14550 --base-port 14650
    mavtwin train --scenario paper-shadowed --physical 1 --vehicles udpout:127.0.0.1:14650
"""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys
import time

from ..wire.cli_args import OneLineParser, list_of, positive
from ..wire.datagram import CallbackDatagrams
from ..wire.errors import UserError
from ..wire.signing import Signing, read_key
from ..wire.urls import parse
from .packaged import packaged_scenarios
from .payload import RatePayload
from .truth import load_world


class Relay:
    """The asyncio adapter around one ``RatePayload``."""

    def __init__(self, payload: RatePayload) -> None:
        self.payload = payload
        self.twin_addr = None
        self.vehicle_addr = None
        self.to_twin = None
        self.to_vehicle = None

    async def open(self, vehicle_url: str, host: str, port: int) -> None:
        loop = asyncio.get_running_loop()
        u = parse(vehicle_url, ("udpout", "udpin"))
        twin_t, _ = await loop.create_datagram_endpoint(lambda: CallbackDatagrams(self._from_twin), local_addr=(host, port))
        self.to_twin = lambda buf: self.twin_addr is not None and twin_t.sendto(buf, self.twin_addr)
        if u.kind == "udpout":
            veh_t, _ = await loop.create_datagram_endpoint(lambda: CallbackDatagrams(self._from_vehicle), remote_addr=(u.host, u.port))
            self.to_vehicle = veh_t.sendto
        else:
            veh_t, _ = await loop.create_datagram_endpoint(lambda: CallbackDatagrams(self._from_vehicle), local_addr=(u.host, u.port))
            self.to_vehicle = lambda buf: self.vehicle_addr is not None and veh_t.sendto(buf, self.vehicle_addr)
        self.transports = (twin_t, veh_t)

    def _from_twin(self, data: bytes, addr) -> None:
        self.twin_addr = addr
        out = self.payload.from_twin(data)
        for buf in out.to_vehicle:
            self.to_vehicle(buf)
        for buf in out.to_twin:
            self.to_twin(buf)

    def _from_vehicle(self, data: bytes, addr) -> None:
        self.vehicle_addr = addr
        for buf in self.payload.from_vehicle(data).to_twin:
            self.to_twin(buf)

    def close(self) -> None:
        for t in getattr(self, "transports", ()):
            t.close()


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="radio-world",
                      description="Relays each vehicle's MAVLink to the twin unchanged and adds its users' true rates "
                                  "(TUNNEL or DEBUG_FLOAT_ARRAY from component 191, as asked), as measured at the vehicle's own position in "
                                  "the scenario's [world].",
                      epilog="example, for ArduCopter SITL started with --serial0 udpclient:127.0.0.1:14550:\n"
                             "  radio-world --world paper-shadowed --vehicles udpin:127.0.0.1:14550 --base-port 14650\n"
                             "  mavtwin train --scenario paper-shadowed --physical 1 --vehicles udpout:127.0.0.1:14650")
    p.add_argument("--world", required=True, metavar="SCENARIO", help="the scenario whose [world] the vehicles measure "
                   "(a packaged name or a .toml path)")
    p.add_argument("--vehicles", type=list_of(str), required=True, metavar="URL[,URL...]",
                   help="how to reach each vehicle: udpin:HOST:PORT where it sends (SITL's udpclient), or udpout:HOST:PORT")
    p.add_argument("--base-port", type=positive(int), default=14650, help="the twin reaches vehicle i at HOST:P+i (default: 14650)")
    p.add_argument("--host", default="127.0.0.1", help="address the twin-side sockets bind (default: 127.0.0.1)")
    p.add_argument("--signing-key", default=None, metavar="FILE", help="sign the payload's frames with this MAVLink 2 key "
                   "(default: unsigned)")
    return p


async def _serve(args) -> dict:
    world = load_world(args.world, packaged_scenarios())
    key = read_key(args.signing_key) if args.signing_key else None
    relays = []
    for i, url in enumerate(args.vehicles):
        r = Relay(RatePayload(world, Signing(key, lambda: int(time.time() * 1e6)) if key else None))
        await r.open(url, args.host, args.base_port + i)
        relays.append(r)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    print(f"radio-world: {world.name}'s world for {len(relays)} vehicle(s); the twin reaches them at "
          f"{args.host}:{args.base_port}-{args.base_port + len(relays) - 1}", flush=True)
    await stop.wait()
    for r in relays:
        r.close()
    return {"reports": [r.payload.reports for r in relays]}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        for url in args.vehicles:
            parse(url, ("udpout", "udpin"))
        summary = asyncio.run(_serve(args))
    except (UserError, OSError) as exc:
        print(f"radio-world: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
