"""The first runs of a fresh install, several at once, on a cold numba cache: does any crash?

numba compiles the package's kernels on first use and caches them beside the modules
(`__pycache__/*.nbi, *.nbc`); several processes that start together on a fresh install all
compile, write and load that cache at the same moment. Each try installs the package's wheel into
a folder of its own (no cache at all), then starts at once two `simulate` runs and a `compare`
(two worker processes of its own), with faulthandler on, and records each process's exit code and
any fatal signal with its traceback.

    python benchmarks/cold_cache.py [--tries 20] [--out benchmarks/cold_cache.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def wheel(folder: Path) -> Path:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", str(REPO), "-w", str(folder)],
                   check=True, capture_output=True, text=True, timeout=900)
    (path,) = folder.glob("scorbot_drake-*.whl")
    return path


def one_try(whl: Path, root: Path, k: int) -> dict:
    site = root / f"site-{k}"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(whl)],
                   check=True, capture_output=True, text=True, timeout=900)
    env = dict(os.environ, PYTHONPATH=str(site), PYTHONFAULTHANDLER="1", MPLBACKEND="Agg")
    cli = [sys.executable, "-m", "scorbot_drake.cli"]
    commands = {
        "simulate_a": [*cli, "simulate", "--scenario", "paper", "--duration", "0.05", "--quiet", "--no-report"],
        "simulate_b": [*cli, "simulate", "--scenario", "touchdown", "--duration", "0.05", "--quiet", "--no-report"],
        "compare": [*cli, "compare", "--scenario", "paper", "--duration", "0.05", "--controllers", "neural", "adaptive",
                    "--workers", "2", "--quiet", "--no-report", "--out", str(root / f"compare-{k}")],
    }
    t0 = time.perf_counter()
    procs = {name: subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for name, cmd in commands.items()}
    out = {}
    for name, p in procs.items():
        stdout, stderr = p.communicate(timeout=900)
        out[name] = {"returncode": p.returncode, "fatal": "Fatal Python error" in stderr or p.returncode < 0,
                     "stderr_tail": stderr[-1500:] if p.returncode else ""}
    cached = len(list(site.rglob("*.nbc")))
    return {"try": k, "wall": time.perf_counter() - t0, "cache_files": cached, "processes": out}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tries", type=int, default=20)
    p.add_argument("--out", default=None, help="a JSON file for the tries (default: print only)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        whl = wheel(root)
        rows = []
        for k in range(1, args.tries + 1):
            row = one_try(whl, root, k)
            rows.append(row)
            codes = {name: r["returncode"] for name, r in row["processes"].items()}
            print(f"try {k:2d}: {codes}, {row['cache_files']} cache files, {row['wall']:.0f} s", flush=True)
    crashed = [r["try"] for r in rows if any(pr["fatal"] for pr in r["processes"].values())]
    failed = [r["try"] for r in rows if any(pr["returncode"] != 0 for pr in r["processes"].values())]
    print(f"{len(rows)} tries of 3 commands (4 processes of the package's at once, a cold cache each): "
          f"{len(crashed)} with a crash, {len(failed)} with a command that failed")
    if args.out:
        Path(args.out).write_text(json.dumps({"tries": rows, "crashed": crashed, "failed": failed}, indent=2) + "\n")
    return 1 if crashed or failed else 0


if __name__ == "__main__":
    sys.exit(main())
