"""How long Ctrl-C takes to end a campaign: SIGINT to ``lvnav montecarlo`` while its workers run,
to the process's exit (status 130, its workers gone).

    python benchmarks/campaign_interrupt.py [--tries 5] [--workers 2] [--signal INT|TERM]

Each try starts a campaign of 50 cheap runs (5 s of flight, dispersions on) in a temporary
folder, waits for its first run record (the workers are then busy with the next runs), sends the
signal and times the exit; it prints each try and the median. Run it from the repository's root.
"""

import argparse
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = "scenarios/vv01_lares.yaml"
CHEAP = ["simulation.end_time_s=5", "dispersions.enabled=true"]
WRAPPER = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
           "from lvnav.cli import main; sys.exit(main())")
"""``lvnav``, with Python's SIGINT handler even when started with SIGINT ignored (a background
job of a shell without job control), as at a terminal."""


def children(pid: int) -> set[int]:
    """The child processes of ``pid`` (Linux /proc)."""
    out = set()
    for tasks in Path(f"/proc/{pid}/task").glob("*/children"):
        out |= {int(p) for p in tasks.read_text().split()}
    return out


def alive(pid: int) -> bool:
    """The process exists and is not a zombie (a zombie has ended, only not yet been reaped)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def one_try(workers: int, signum: int) -> tuple[float, int, int]:
    """(seconds from the signal to the exit, exit status, processes left behind)."""
    with tempfile.TemporaryDirectory(prefix="lvnav-interrupt-") as tmp:
        out = Path(tmp) / "campaign"
        args = [sys.executable, "-c", WRAPPER, "montecarlo", SCENARIO, "--runs", "50",
                "--workers", str(workers), "--quiet", "-o", str(out)]
        for item in CHEAP:
            args += ["--set", item]
        cli = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 300
        while not list((out / "runs").glob("seed_*.json")) and time.monotonic() < deadline:
            time.sleep(0.02)
        family = children(cli.pid)
        sent = time.monotonic()
        cli.send_signal(signum)
        cli.communicate(timeout=300)
        took = time.monotonic() - sent
        time.sleep(0.5)
        left = [p for p in family if alive(p)]
        return took, cli.returncode, len(left)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tries", type=int, default=5)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--signal", choices=["INT", "TERM"], default="INT")
    args = p.parse_args()
    signum = signal.Signals[f"SIG{args.signal}"]
    times = []
    for k in range(args.tries):
        took, status, left = one_try(args.workers, signum)
        times.append(took)
        print(f"try {k + 1}: {took:.3f} s, exit status {status}, processes left {left}")
    print(f"median {statistics.median(times):.3f} s over {args.tries} tries "
          f"(SIG{args.signal}, {args.workers} workers)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
