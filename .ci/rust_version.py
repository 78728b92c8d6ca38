"""Reads `cargo metadata` on stdin: every workspace crate inherits the workspace's
rust-version, no locked dependency declares a newer one, and the toolchain is not older."""
import json
import subprocess
import sys


def version(v):
    return tuple(int(x) for x in v.split(".")) + (0,) * (3 - len(v.split(".")))


meta = json.load(sys.stdin)
members = set(meta["workspace_members"])
ours = {p["name"]: p.get("rust_version") for p in meta["packages"] if p["id"] in members}
declared = set(ours.values())
if len(declared) != 1 or None in declared:
    sys.exit(f"every crate must inherit one rust-version: {ours}")
msrv = declared.pop()
newer = [
    f"{p['name']} {p['version']} needs {p['rust_version']}"
    for p in meta["packages"]
    if p["id"] not in members and p.get("rust_version") and version(p["rust_version"]) > version(msrv)
]
if newer:
    sys.exit(f"rust-version {msrv} is below what dependencies need: " + "; ".join(newer))
rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True, check=True).stdout
if version(rustc.split()[1].split("-")[0]) < version(msrv):
    sys.exit(f"{rustc.strip()} is older than rust-version {msrv}")
print(f"rust-version {msrv}: {len(ours)} crates inherit it; no dependency needs more; {rustc.strip()}")
