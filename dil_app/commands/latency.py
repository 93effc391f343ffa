"""``dil latency``: how late this machine wakes a real-time loop that does no work at all.

``dil drive`` counts a step late when its block finishes more than 1 ms after the step was
due. Part of that lateness is the program's (physics, driver, ECU, adapters) and part is the
machine's: how late the kernel, and on a virtual machine the host, runs a thread whose timer
has fired. This command measures the machine's part alone: the same :class:`Pacer`, the same
2 ms blocks and the same accounting as ``dil drive``, with nothing between a release and
its finish. Whatever it counts late, no program can avoid on this machine; a ``dil drive``
session's figures are to be read against it (``cyclictest`` from Debian's ``rt-tests``
measures the same thing in C).

Measured here (a 2-core Firecracker virtual machine): idle, 126 of 120 000 steps late, worst
27.9 ms; during a `dil drive` session with a browser, 816 of 600 000, worst 39.5 ms; cyclictest
saw 26-36 wake-ups a minute more than 2 ms late on each CPU, worst 10-54 ms. The README has
the `dil drive` figures beside them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from dil_app.commands.outputs import add_force_option, check_output
from dil_app.errors import DilError
from dil_app.proc import steal_seconds, virtual_machine


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil latency``."""
    parser.description = ("Runs the real-time pacer of dil drive with no work in its blocks and counts "
                          "late steps the same way: the machine's own scheduling latency.")
    parser.add_argument("--duration", type=float, default=30.0, help="seconds to measure (default 30)")
    parser.add_argument("--block-ms", type=float, default=2.0, help="block length [ms] (default 2, as dil drive)")
    parser.add_argument("--json", default=None, metavar="FILE",
                        help="also write the figures to this JSON file (an existing one needs --force)")
    add_force_option(parser)


def measure(pacer, seconds: float, block_steps: int) -> dict:
    """Run ``pacer`` through ``seconds`` of empty blocks; its figures (and the host's steal time)."""
    steps = int(round(seconds / pacer.dt))
    steal0 = steal_seconds()
    k = 0
    pacer.start(0)
    try:
        while k < steps:
            pacer.release(k)
            pacer.finished(k, block_steps)
            k += block_steps
    finally:
        f = pacer.figures()
        pacer.close()
    steal1 = steal_seconds()
    return {
        "duration_s": seconds, "block_ms": 1e3 * block_steps * pacer.dt, "scheduling": f.realtime,
        "raised": pacer.realtime_granted,
        "steps": f.steps, "late_steps": f.late_steps, "stalls": f.stalls, "worst_late_ms": f.worst_late_ms,
        "late_histogram": dict(f.late_histogram), "tolerance_ms": 1e3 * pacer.tolerance,
        "cpu_percent": f.cpu_percent,
        # the time the host ran something else while this machine's CPUs wanted to run (Linux's
        # /proc/stat; None elsewhere: dil_app.proc)
        "steal_s": steal1 - steal0 if steal0 is not None and steal1 is not None else None,
        "virtual_machine": virtual_machine(),
    }


def run(args: argparse.Namespace) -> int:
    """Measure the machine's scheduling latency with the paced loop of ``dil drive`` doing no work."""
    from dil_app.runtime.pacer import Pacer

    if not args.duration > 0:
        raise DilError("--duration: must be > 0 s")
    if not 1.0 <= args.block_ms <= 100.0 or abs(args.block_ms - round(args.block_ms)) > 1e-9:
        raise DilError(f"--block-ms: a whole number of 1 ms steps within 1..100, got {args.block_ms:g}")
    if args.json:
        check_output(args.json, force=args.force, what="--json")
    print(f"dil latency: {args.duration:g} s of empty {args.block_ms:g} ms blocks, paced as dil drive paces them",
          flush=True)
    pacer = Pacer(0.001)
    r = measure(pacer, args.duration, int(round(args.block_ms)))
    if pacer.notice:
        print(f"  {pacer.notice}")
    print(f"  scheduling {r['scheduling']}; steps late {r['late_steps']} of {r['steps']} "
          f"(> {r['tolerance_ms']:.1f} ms) in {r['stalls']} stalls, worst lateness {r['worst_late_ms']:.2f} ms")
    if r["late_histogram"]:
        print("  late steps by lateness: " + ", ".join(f"{b} {n}" for b, n in r["late_histogram"].items()))
    if r["steal_s"] is not None:
        print(f"  host steal time {r['steal_s']:.2f} s of CPU ({'virtual machine' if r['virtual_machine'] else 'no hypervisor flag'})")
    if r["late_steps"] == 0:
        print("  this machine wakes the loop in time: dil drive's late steps, if any, are the program's")
    else:
        why = []
        if not r["raised"]:
            why.append(f"no raised priority: {r['scheduling']}")
        if r["virtual_machine"]:
            why.append("a virtual machine: the host's scheduler delays its CPUs, which no program inside can undo")
        print("  with no work at all this machine runs some steps late" + (f": {'; '.join(why)}" if why else "")
              + "; dil drive's figures on it are bounded below by these")
    if args.json:
        try:
            Path(args.json).write_text(json.dumps(r, indent=2) + "\n")
        except OSError as e:
            raise DilError(f"--json: cannot write {args.json}: {e.strerror}") from None
    return 0
