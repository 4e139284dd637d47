"""The floor under ``lowlevel.cpu_share``: the CPU of a Python process whose Zenoh
subscriber receives N samples a second and does nothing with them but copy the
payload, on the thread the samples arrive on, as a host's subscribers run
(``lagr.hosting.session.in_arrival_order``). The low-level host hears
about 160 a second on the simulator's clock (100 clock ticks, 50 batches of the
vehicle's frames, 10 commands; its own frames are not sent back to it) and 60 on
the system clock.

    python3 -m tools.zenoh_floor 160
"""

from __future__ import annotations

import subprocess
import sys
import time

from deploy.processes import cpu_seconds, router_process
from lagr.hosting.session import open_client

SUB = r'''
import sys, time
from lagr.hosting.session import in_arrival_order, open_client
s = open_client(sys.argv[1]); n = [0]
def cb(sample):
    sample.payload.to_bytes(); n[0] += 1
sub = s.declare_subscriber("bench/x", in_arrival_order(cb))
print("ready", flush=True); time.sleep(30)
'''


def subscriber_cpu(rate: float, seconds: float = 10.0) -> float:
    with router_process() as ep:
        return _measure(ep, rate, seconds)


def _measure(ep: str, rate: float, seconds: float) -> float:
    p = subprocess.Popen([sys.executable, "-c", SUB, ep], stdout=subprocess.PIPE, text=True)
    session = open_client(ep)
    try:
        p.stdout.readline()
        pub = session.declare_publisher("bench/x")
        payload = bytes(40)  # a CanFrame's CDR is about this size

        period, nxt = 1.0 / rate, time.monotonic()

        def send_for(duration: float) -> None:
            nonlocal nxt
            end = time.monotonic() + duration
            while time.monotonic() < end:
                pub.put(payload)
                nxt += period
                time.sleep(max(0.0, nxt - time.monotonic()))

        send_for(2.0)  # settle
        a, t0 = cpu_seconds(p.pid), time.monotonic()
        send_for(seconds)
        return (cpu_seconds(p.pid) - a) / (time.monotonic() - t0)
    finally:
        p.kill()
        session.close()


if __name__ == "__main__":
    for rate in [float(v) for v in sys.argv[1:]] or [160.0]:
        print(f"{rate:.0f} samples/s: subscriber CPU {subscriber_cpu(rate):.3f} cores")
