"""What ``pip install delta-pin`` adds to a fresh virtual environment, in MB (issue 20, item 1).

A new ``python3 -m venv`` (no system site packages), then ``pip install TARGET`` (default:
this checkout; a wheel path or ``".[extra]"`` works too); the size of its site-packages
beyond the bare venv's (pip itself), and the largest distributions in it (each counted from
the files its metadata lists). The budget is 600 MB for the runtime install (no extra); the
exit status is 1 above ``--budget``. pip's cache is used, so a second run is fast.

Run: python benchmarks/bench_install.py [TARGET] [--budget 600] [--top 12]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Run inside the new venv: the bytes of each distribution's files, and of site-packages.
_SIZES = r"""
import json, os, sysconfig
from importlib import metadata
site = sysconfig.get_paths()["purelib"]
total = 0
for d, _, names in os.walk(site):
    for n in names:
        p = os.path.join(d, n)
        if not os.path.islink(p):
            total += os.path.getsize(p)
per = {}
for dist in metadata.distributions():
    size = 0
    for f in dist.files or ():
        p = dist.locate_file(f)
        if os.path.isfile(p) and not os.path.islink(p):
            size += os.path.getsize(p)
    per[dist.metadata["Name"]] = size
print(json.dumps({"total": total, "per": per}))
"""


def _sizes(python: Path) -> dict[str, object]:
    out = subprocess.run([str(python), "-c", _SIZES], check=True, capture_output=True, text=True)
    data: dict[str, object] = json.loads(out.stdout)
    return data


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("target", nargs="?", default=str(ROOT), help="what pip installs")
    parser.add_argument("--budget", type=float, default=600.0, help="MB (default 600)")
    parser.add_argument("--top", type=int, default=12, help="largest distributions shown")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-install-") as tmp:
        env = Path(tmp) / "venv"
        subprocess.run(["python3", "-m", "venv", str(env)], check=True)
        python = env / "bin" / "python"
        bare = _sizes(python)
        target = args.target
        base = target.split("[", 1)[0]
        if Path(base).exists():  # a local folder or wheel: pip runs in the temporary folder
            target = str(Path(base).resolve()) + target[len(base) :]
        t0 = time.perf_counter()
        pip = subprocess.run(
            [str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", target],
            capture_output=True,
            text=True,
            cwd=tmp,
        )
        wall = time.perf_counter() - t0
        if pip.returncode:
            sys.stderr.write(pip.stderr[-4000:])
            return 2
        after = _sizes(python)
    mb = 1e-6
    added = (int(after["total"]) - int(bare["total"])) * mb  # type: ignore[call-overload]
    per: dict[str, int] = after["per"]  # type: ignore[assignment]
    print(f"pip install {args.target}: {added:.0f} MB added to a fresh venv in {wall:.0f} s")
    print(f"{len(per) - len(bare['per'])} distributions; the largest:")  # type: ignore[arg-type]
    for name, size in sorted(per.items(), key=lambda kv: -kv[1])[: args.top]:
        print(f"  {size * mb:7.1f} MB  {name}")
    if added > args.budget:
        print(f"over the budget of {args.budget:.0f} MB", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
