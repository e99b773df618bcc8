"""Where the time of a firmware-in-the-loop flight goes, and how fast it runs against real time.

    python scripts/bench_sitl.py                       # x4, 2 s flights, lock step at 8 kHz
    python scripts/bench_sitl.py --loop-rates 8000,4000,2000,1000 --build   # and the lower loop rates

Measured in one process, interleaved (A, B, A, B, ...), best of --repeat, the machine's load beside
every figure:

* ``round trip``: Betaflight answering rest frames as fast as it can (send, wait for the answer):
  the UDP round trip with the firmware's loop in it, per packet;
* ``engine + bridge``: the same flight with a link that answers at once (no firmware): MuJoCo's step,
  the IMU model at the loop rate, the engine's bookkeeping and the bridge's own work, per loop;
* ``flight``: the acro_roll_step script flown by Betaflight, pipelined (the default: the firmware
  computes loop k while MuJoCo steps) and not (--no-pipeline), with the realtime factor
  (simulated / wall seconds from the first to the last state packet) and the per-loop breakdown;
* per loop rate (a lock-step build each; --build builds the missing ones): the flight's realtime factor.

Beside the wall times, the CPU time per loop of mjrotor's process and of the firmware's (from
/proc): on a machine others load, wall times grow with the load, CPU times much less; with a core
each, a pipelined loop cannot be faster than the larger of the two.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from benchutil import load_average

from mjrotor.firmware.betaflight.build import Variant, ensure_binary, find_binary
from mjrotor.firmware.betaflight.link import BetaflightLink
from mjrotor.firmware.betaflight.mixer import choose_mixer
from mjrotor.firmware.flight import fly_firmware
from mjrotor.firmware.link import SensorFrame
from mjrotor.firmware.rc import load_script
from mjrotor.model.airframe import load_airframe


def load() -> str:
    return load_average()


class InstantLink:
    """A lock-step link without a firmware: it answers every frame at once with the hover outputs."""

    lockstep = True
    name = "instant"

    def __init__(self, airframe, period: float) -> None:
        from mjrotor.firmware.betaflight.config import MOTOR_IDLE, hover_throttle

        self.period = period
        self.n_motors = airframe.n_rotors
        self._hover = hover_throttle(airframe)
        u = MOTOR_IDLE + (1 - MOTOR_IDLE) * (1000 * self._hover - 50) / 950
        self._u = np.full(self.n_motors, u)

    def hover_throttle(self) -> float:
        return self._hover

    def send(self, frame: SensorFrame, rc: np.ndarray) -> None:
        pass

    def receive(self) -> np.ndarray:
        return self._u

    def describe(self) -> dict:
        return {"firmware": "none", "mode": "lockstep", "loop_rate_hz": round(1 / self.period)}

    def close(self) -> None:
        pass


def round_trip(af, binary, n: int) -> float:
    """Median us per rest frame answered."""
    v = Variant()
    link = BetaflightLink(af, binary, v, choose_mixer(af))
    link.start()
    try:
        times = []
        frame = SensorFrame()
        rc = np.zeros(6)
        for k in range(n):
            frame.time = k * v.period
            t0 = time.perf_counter()
            link.send(frame, rc)
            link.receive()
            times.append(time.perf_counter() - t0)
        return 1e6 * statistics.median(times)
    finally:
        link.close()


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process (its threads included), s."""
    with open(f"/proc/{pid}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def flight(af, binary, variant: Variant, seconds: float, pipeline: bool) -> dict:
    link = BetaflightLink(af, binary, variant, choose_mixer(af))
    link.start()
    try:
        assert link.process is not None and link.process.pid is not None
        fw0, me0 = cpu_seconds(link.process.pid), time.process_time()
        f = fly_firmware(af, link, load_script("acro_roll_step"), duration=seconds, pipeline=pipeline)
        fw, me = cpu_seconds(link.process.pid) - fw0, time.process_time() - me0
    finally:
        link.close()
    n = f.bridge.ticks
    return {"rtf": f.result.metrics["realtime_factor"], "cpu_us": 1e6 * me / n, "fw_cpu_us": 1e6 * fw / n,
            **f.bridge.timing()}


def instant(af, seconds: float, period: float) -> dict:
    me0 = time.process_time()
    f = fly_firmware(af, InstantLink(af, period), load_script("acro_roll_step"), duration=seconds)
    me = time.process_time() - me0
    return {"rtf": f.result.metrics["realtime_factor"], "cpu_us": 1e6 * me / f.bridge.ticks, "fw_cpu_us": 0.0,
            **f.bridge.timing()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--airframe", default="x4")
    p.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per flight")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--packets", type=int, default=8000)
    p.add_argument("--loop-rates", default="8000", help="comma-separated lock-step loop rates (Hz)")
    p.add_argument("--build", action="store_true", help="build the missing loop-rate binaries first")
    args = p.parse_args()
    af = load_airframe(args.airframe)
    binary = ensure_binary(Variant())
    print(f"{af.name}, {args.seconds:g} s flights (acro_roll_step), best of {args.repeat}, interleaved")
    best: dict[str, dict] = {}

    def keep(key: str, result: dict) -> None:
        if key not in best or result["rtf"] > best[key]["rtf"]:
            best[key] = result

    rt = []
    for _ in range(args.repeat):
        rt.append(round_trip(af, binary, args.packets))
        keep("engine + bridge (no firmware)", instant(af, args.seconds, Variant().period))
        keep("flight, pipelined", flight(af, binary, Variant(), args.seconds, True))
        keep("flight, not pipelined", flight(af, binary, Variant(), args.seconds, False))
        print(f"  round {_ + 1}: {load()}", flush=True)
    print(f"round trip (rest frames, Betaflight answering): {min(rt):.1f} us median per packet   [{load()}]")
    for key, r in best.items():
        print(f"{key:32s} realtime factor {r['rtf']:.3f}   per loop: engine {r['engine_us']:.0f} us, firmware wait "
              f"{r['firmware_wait_us']:.0f} us, bridge {r['bridge_us']:.0f} us; CPU per loop: mjrotor "
              f"{r['cpu_us']:.0f} us, firmware {r['fw_cpu_us']:.0f} us   [{load()}]")
    rates = [int(r) for r in args.loop_rates.split(",") if r]
    for rate in rates:
        variant = Variant(loop_rate_hz=rate)
        b = find_binary(variant)
        if b is None and args.build:
            b = ensure_binary(variant)
        if b is None:
            print(f"{rate} Hz: no binary (--build builds it)")
            continue
        results = [flight(af, b, variant, args.seconds, True) for _ in range(args.repeat)]
        r = max(results, key=lambda x: x["rtf"])
        print(f"loop rate {rate:5d} Hz: realtime factor {r['rtf']:.3f} (per loop {1e6 / rate:.0f} us simulated: engine "
              f"{r['engine_us']:.0f} us, firmware wait {r['firmware_wait_us']:.0f} us, bridge {r['bridge_us']:.0f} us; "
              f"CPU mjrotor {r['cpu_us']:.0f} us, firmware {r['fw_cpu_us']:.0f} us)   [{load()}]")


if __name__ == "__main__":
    main()
