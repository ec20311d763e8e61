"""`fts --help` start-up time against the bare `import typer, rich` (issue #2 budget: <= 2x).

Run: python benchmarks/cli_startup.py [repeats]
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import time


def best_of(cmd: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 15
    fts = shutil.which("fts")
    help_cmd = [fts, "--help"] if fts else [sys.executable, "-m", "fts_tool", "--help"]
    base = best_of([sys.executable, "-c", "import typer, rich"], repeats)
    helped = best_of(help_cmd, repeats)
    print(f"import typer, rich : {base * 1e3:7.1f} ms (median of {repeats})")
    print(f"fts --help         : {helped * 1e3:7.1f} ms")
    print(f"ratio              : {helped / base:7.2f}  (budget <= 2.00)")


if __name__ == "__main__":
    main()
