"""Upload time over MAVLink for 100, 1,000 and 5,000 items, on loopback and through 20 % loss.

Loopback: UDP on 127.0.0.1 to MAVSDK's vehicle-side mission server (MissionRawServer, an
independent implementation). 20 % loss in both directions: a loss-injecting UDP relay to the
ArduPilot-like test vehicle of the test suite (MAVSDK abandons a transfer at that loss). Every
upload is followed by a verifying download, timed separately.

    python benchmarks/bench_link.py              # all sizes
    python benchmarks/bench_link.py 100 1000     # some sizes
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from mavlink_peers import ArduLikeVehicle, LossyRelay, free_port, mavsdk_vehicle  # noqa: E402
from test_link import big_mission  # noqa: E402

from auvmission.link import connect  # noqa: E402


def timed(url: str, n: int) -> tuple[float, float, int]:
    mission = big_mission(n)
    with connect(url) as link:
        link.wait_vehicle(timeout_s=15)
        t = time.perf_counter()
        result = link.upload(mission)
        up = time.perf_counter() - t
        t = time.perf_counter()
        link.verify(mission)
        return up, time.perf_counter() - t, result.resends


def main() -> None:
    sizes = [int(a) for a in sys.argv[1:]] or [100, 1000, 5000]
    print("items  link                          upload s  items/s  verify s  resends")
    for n in sizes:
        port = free_port()
        with mavsdk_vehicle(f"udpin://0.0.0.0:{port}"):
            up, ver, resends = timed(f"udpout:127.0.0.1:{port}", n)
        print(
            f"{n:5d}  loopback, MAVSDK vehicle      {up:8.2f}  {n / up:7.0f}  {ver:8.2f}  {resends:7d}",
            flush=True,
        )
    for n in sizes:
        port = free_port()
        vehicle = ArduLikeVehicle(port)
        vehicle.start()
        relay = LossyRelay(port, loss=0.20, seed=1)
        relay.start()
        try:
            up, ver, resends = timed(f"udpout:127.0.0.1:{relay.port}", n)
        finally:
            relay.stop()
            vehicle.stop()
        print(
            f"{n:5d}  20 % loss, ArduPilot-like     {up:8.2f}  {n / up:7.0f}  {ver:8.2f}  {resends:7d}",
            flush=True,
        )


if __name__ == "__main__":
    main()
