"""The twin over TCP (as ArduPilot SITL's port 5760 offers), with frames split across reads."""

import selectors
import socket
import threading

from mavtwin.link.session import SessionConfig
from mavtwin.twin.fleet import PhysicalFleet


class TcpToUdpBridge:
    """Serves one TCP client and relays to a UDP vehicle, cutting the stream into 7-byte
    pieces so that frames straddle reads."""

    def __init__(self, vehicle_port: int) -> None:
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind(("127.0.0.1", 0))
        self.server.listen(1)
        self.port = self.server.getsockname()[1]
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        self.server.settimeout(10)
        conn, _ = self.server.accept()
        sel = selectors.DefaultSelector()
        sel.register(conn, selectors.EVENT_READ)
        sel.register(self.udp, selectors.EVENT_READ)
        while not self.stop:
            for key, _ in sel.select(0.05):
                if key.fileobj is conn:
                    try:
                        data = conn.recv(65536)
                    except ConnectionResetError:  # the twin closed its end first: the flight is over
                        data = b""
                    if not data:
                        return
                    self.udp.sendto(data, self.vehicle)
                else:
                    data = self.udp.recv(65536)
                    for i in range(0, len(data), 7):
                        conn.sendall(data[i : i + 7])
        conn.close()

    def close(self) -> None:
        self.stop = True
        self.thread.join(2)
        self.server.close()
        self.udp.close()


def test_twin_brings_up_and_flies_over_tcp(fleet_factory):
    proc = fleet_factory(1, "--speedup", "4")
    bridge = TcpToUdpBridge(proc.base_port)
    fleet = PhysicalFleet([f"tcp:127.0.0.1:{bridge.port}"], None, SessionConfig())
    try:
        fleet.bring_up(timeout_s=30)
        for _ in range(3):
            fleet.step([(6.0, 0.0, 0.0)])
        s = fleet.sessions[0]
        assert s.ready and fleet.mirrors[0].ned[0] > 5.0
        assert s.codec.rejects.total == 0  # split frames were reassembled, not dropped
        assert s.traffic.lost == 0
    finally:
        fleet.close()
        bridge.close()
