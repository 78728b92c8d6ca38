#!/usr/bin/env python3
"""Where one agent's instructions go per tick, measured inside a live swarm.

Runs `swarm bench run` twice with one agent process under valgrind's callgrind (every
other process runs natively; the lock step waits for the slow one, so the swarm's own
timing means nothing here), once for TICKS_SHORT and once for TICKS_LONG ticks, and
prints, per function, the inclusive instructions of the difference divided by the extra
ticks: the start-up (scenario, domain, iceoryx2 nodes and services) cancels out.

    cargo build --release
    python3 docs/benchmarks/agent_profile.py                  # weak 64, agent 20
    python3 docs/benchmarks/agent_profile.py --agents 16 --id 3 --top 40
    python3 docs/benchmarks/agent_profile.py --keep /tmp/prof   # and keep callgrind's files

`swarm` finds `agent` and `world` beside itself, so the binaries are copied into a
temporary folder with a wrapper in place of `agent` that starts the chosen one under
valgrind; the folder is removed at the end. Needs valgrind (callgrind_annotate) and a
release build. Each run takes about as long as the swarm at the valgrind agent's pace
(weak 64: 1000 ticks in about 15 s, 3000 in 35 s).
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RELEASE = os.path.join(ROOT, "target", "release")

WRAPPER = """#!/bin/bash
prev=
for a in "$@"; do
  if [ "$prev" = "--id" ]; then id=$a; fi
  prev=$a
done
if [ "$id" = "{id}" ]; then
  exec valgrind --tool=callgrind --callgrind-out-file={out} {real} "$@"
fi
exec {real} "$@"
"""


def inclusive(path):
    """Function -> inclusive instructions, from callgrind_annotate."""
    text = subprocess.run(
        ["callgrind_annotate", "--inclusive=yes", "--threshold=100", "--auto=no", path],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    ).stdout
    costs = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+) \([ \d.]+%\)\s+([^\s*<>=].*)", line)
        if not m:
            continue
        name = m.group(2).split(" [")[0]
        name = name.split(":", 1)[1] if ":" in name else name
        value = int(m.group(1).replace(",", ""))
        costs[name] = max(costs.get(name, 0), value)
    return costs


def run(folder, scenario, agents, ticks, agent_id):
    out = os.path.join(folder, f"callgrind-{ticks}.out")
    wrapper = os.path.join(folder, "agent")
    with open(wrapper, "w") as f:
        f.write(WRAPPER.format(id=agent_id, out=out, real=os.path.join(folder, "agent.real")))
    os.chmod(wrapper, 0o755)
    command = [
        os.path.join(folder, "swarm"), "bench", "run", scenario, "--weak",
        "--agents", str(agents), "--ticks", str(ticks),
        "--deadline-ms", "600000", "--startup-s", "600",
    ]
    print(f"running {ticks} ticks of {agents} agents, agent {agent_id} under callgrind",
          file=sys.stderr)
    done = subprocess.run(command, capture_output=True, text=True, timeout=3600)
    if done.returncode != 0 or not os.path.exists(out):
        sys.exit(f"agent_profile: the swarm failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return inclusive(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?",
                        default=os.path.join(ROOT, "docs", "benchmarks", "next_tick.toml"))
    parser.add_argument("--agents", type=int, default=64, help="team size (weak scaling)")
    parser.add_argument("--id", type=int, default=20, help="the agent measured")
    parser.add_argument("--short", type=int, default=1000, help="ticks of the first run")
    parser.add_argument("--long", type=int, default=3000, help="ticks of the second run")
    parser.add_argument("--top", type=int, default=30, help="functions printed")
    parser.add_argument("--keep", metavar="DIR",
                        help="copy the two callgrind outputs here (for callgrind_annotate "
                             "of a source file, line by line)")
    args = parser.parse_args()
    if not 0 <= args.id < args.agents:
        sys.exit(f"agent_profile: --id {args.id} is not an agent of {args.agents}")
    if args.long <= args.short:
        sys.exit("agent_profile: --long must be more ticks than --short")
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            sys.exit(f"agent_profile: {tool} not found (apt install valgrind)")
    for binary in ("swarm", "world", "agent"):
        if not os.path.exists(os.path.join(RELEASE, binary)):
            sys.exit(f"agent_profile: {RELEASE}/{binary} missing: cargo build --release")
    with tempfile.TemporaryDirectory(prefix="agent-profile-") as folder:
        for binary in ("swarm", "world"):
            shutil.copy2(os.path.join(RELEASE, binary), folder)
        shutil.copy2(os.path.join(RELEASE, "agent"), os.path.join(folder, "agent.real"))
        short = run(folder, args.scenario, args.agents, args.short, args.id)
        long = run(folder, args.scenario, args.agents, args.long, args.id)
        if args.keep:
            os.makedirs(args.keep, exist_ok=True)
            for ticks in (args.short, args.long):
                shutil.copy2(os.path.join(folder, f"callgrind-{ticks}.out"), args.keep)
    ticks = args.long - args.short
    rows = sorted(((long.get(k, 0) - short.get(k, 0)) / ticks, k) for k in set(short) | set(long))
    rows.reverse()
    print(f"instructions per tick of agent {args.id} of {args.agents} "
          f"({args.short} and {args.long} ticks), inclusive:")
    for cost, name in rows[: args.top]:
        print(f"{cost:10.0f}  {name[:150]}")


if __name__ == "__main__":
    main()
