"""Benchmark: the exact solver on the MADP toolbox's benchmark suite, against MADP's optima.

For every MADP problem that fits the model (two agents, finite, silent) -- the files under
``tests/data/madp/`` -- and each discount with published optima (MADP's database lists some
problems at its single-precision 0.9, ``0.8999999761581421``, which is run as that float),
horizons 1, 2, ... are solved, each in a child process with a wall-clock limit of
``--timeout`` seconds (default 60), until one runs out of time or ``--max-horizon`` is
reached. A row gives the published value (``tests/data/madp/optimal_values.txt``) where there
is one, ours (the value of the returned policy: evaluated exactly in Fractions where the
tables are small, else in float64), the absolute difference and the seconds (reading the file
included). The summary gives, per problem, the largest horizon finished within the limit.

The ablation solves Dec-Tiger h=5 and GridSmall h=4 with each speed-up switched off in turn,
in the same run: the plain scheme (centralised POMDP bound, every joint rule tabulated and
sorted, every last-stage rule tabulated), + incremental expansion, + the Q_BG bound; it also
times reading box pushing with the float reader against the exact Fraction reader of the code
before this benchmark (``git show 66f63c1:theory/dpomdp_format.py``), where git has it.

Usage: ``.venv/bin/python benchmarks/madp_suite.py [--timeout 60] [--max-horizon 8]
[--output results/benchmarks/madp_suite.txt] [--replace]``; writes the table as text and the
rows as JSON beside it (``.json``), atomically, refusing to replace different files unless
``--replace``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from empirics.atomic import write_text_atomic  # noqa: E402

DATA = REPO / "tests" / "data" / "madp"
DEFAULT_OUTPUT = REPO / "results" / "benchmarks" / "madp_suite.txt"
F32_09 = 0.8999999761581421  # MADP's 0.9 in single precision

#: (file, name in MADP's database, discounts run). The file's own discount comes first.
SUITE = [
    ("dectiger.dpomdp", ("dectiger", "DecTiger"), (1.0, F32_09)),
    ("broadcastChannel.dpomdp", ("broadcastChannel",), (1.0, F32_09)),
    ("recycling.dpomdp", ("recycling",), (0.9, 1.0, F32_09)),
    ("GridSmall.dpomdp", ("GridSmall",), (0.9, 1.0, F32_09)),
    ("dectiger_skewed.dpomdp", ("dectiger_skewed",), (1.0,)),
    ("2generals.dpomdp", ("2generals",), (1.0,)),
    ("prisoners.dpomdp", ("prisoners",), (1.0,)),
    ("relay4.dpomdp", ("relay4",), (0.95,)),
    ("boxPushingUAI07.dpomdp.gz", ("boxPushingUAI07",), (1.0,)),
    ("Mars.dpomdp.gz", ("Mars",), (1.0,)),
    ("fireFighting_2_3_3.dpomdp.gz", ("fireFighting_2_3_3",), (1.0,)),
    ("Grid3x3corners.dpomdp.gz", ("Grid3x3corners",), (1.0,)),
]


def published() -> dict[tuple[str, float, int], float]:
    """MADP's optima: ``{(name, discount, horizon): value}`` (0.9500000000000001 is 0.95)."""
    out = {}
    lines = (DATA / "optimal_values.txt").read_text().splitlines()[1:]
    for line in lines:
        name, g, h, v = line.split()
        g = 0.95 if g == "0.9500000000000001" else float(g)
        out[(name, g, int(h))] = float(v)
    return out


def _solve_child(path: str, horizon: int, discount: float, kwargs: dict, conn) -> None:
    """Read, solve and evaluate in a child process; send the record (or the error)."""
    try:
        from argparse import Namespace

        from theory import commands

        start = time.perf_counter()
        if kwargs:  # ablation: the library call with the switches
            from theory.dpomdp_format import read_dpomdp
            from theory.evaluate import solve

            model = read_dpomdp(path, horizon=horizon).with_discount(discount)
            sol = solve(model, **kwargs)
            conn.send({"value": float(sol.exact_value), "exact": False, "stats": sol.stats})
        else:  # the command itself, as a user runs it
            import contextlib
            import io

            out = io.StringIO()
            args = Namespace(
                path=path,
                horizon=horizon,
                discount=discount,
                max_memory=4 * 2**30,
                json=True,
            )
            with contextlib.redirect_stdout(out):
                rc = commands.run_cli(args)
            if rc != 0:
                conn.send({"error": f"exit {rc}"})
                return
            conn.send(json.loads(out.getvalue()))
        conn.send(time.perf_counter() - start)
    except BaseException as exc:  # noqa: BLE001 - reported in the table
        conn.send({"error": f"{type(exc).__name__}: {exc}"[:200]})


def timed(path: Path, horizon: int, discount: float, timeout: float, **kwargs) -> dict:
    """One solve in a child process: the record with ``seconds``, or ``timeout``/``error``."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_solve_child, args=(str(path), horizon, discount, kwargs, child))
    start = time.perf_counter()
    proc.start()
    child.close()
    record: dict = {}
    if parent.poll(timeout):
        record = parent.recv()
        if "error" not in record:
            record["seconds"] = parent.recv() if parent.poll(5) else time.perf_counter() - start
    else:
        record = {"timeout": True, "seconds": timeout}
    proc.kill()
    proc.join()
    return record


@dataclass(frozen=True)
class Row:
    problem: str
    discount: float
    horizon: int
    published: float | None
    value: float | None
    exact: bool | None
    difference: float | None
    seconds: float
    status: str  # "ok", "timeout" or an error


def run_suite(timeout: float, max_horizon: int) -> list[Row]:
    pub = published()
    rows = []
    for file, names, discounts in SUITE:
        for g in discounts:
            for h in range(1, max_horizon + 1):
                ref = next((pub[(n, g, h)] for n in names if (n, g, h) in pub), None)
                rec = timed(DATA / file, h, g, timeout)
                if "error" in rec or rec.get("timeout"):
                    status = rec.get("error", "timeout")
                    rows.append(
                        Row(names[0], g, h, ref, None, None, None, rec.get("seconds", 0), status)
                    )
                    print(f"{names[0]} g={g} h={h}: {status}", file=sys.stderr, flush=True)
                    break
                v = rec["value"]
                diff = None if ref is None else abs(v - ref)
                rows.append(Row(names[0], g, h, ref, v, rec["exact"], diff, rec["seconds"], "ok"))
                print(
                    f"{names[0]} g={g} h={h}: {v} ({rec['seconds']:.2f} s)",
                    file=sys.stderr,
                    flush=True,
                )
    return rows


ABLATION = [
    ("plain: POMDP bound, every rule tabulated", dict(heuristic="pomdp", incremental=False)),
    ("+ incremental expansion", dict(heuristic="pomdp", incremental=True)),
    ("+ Q_BG bound (the default)", dict(heuristic="qbg", incremental=True)),
]


def run_ablation(timeout: float) -> list[dict]:
    out = []
    for file, h, g in (("dectiger.dpomdp", 5, 1.0), ("GridSmall.dpomdp", 4, 1.0)):
        for label, kw in ABLATION:
            rec = timed(DATA / file, h, g, timeout, **kw)
            out.append({"problem": file.split(".")[0], "horizon": h, "variant": label, **rec})
            print(f"ablation {file} h={h} {label}: {rec}", file=sys.stderr, flush=True)
    return out


def reader_times(timeout: float) -> list[dict]:
    """Seconds to read box pushing: the float reader now, and the exact reader of 66f63c1."""
    path = DATA / "boxPushingUAI07.dpomdp.gz"
    out = []
    code_now = (
        "import time; from theory.dpomdp_format import read_dpomdp; t = time.perf_counter(); "
        f"read_dpomdp({str(path)!r}, horizon=2); print(time.perf_counter() - t)"
    )
    old = subprocess.run(
        ["git", "show", "66f63c1:theory/dpomdp_format.py"], cwd=REPO, capture_output=True, text=True
    )
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("float reader (now)", code_now)]
        if old.returncode == 0:
            Path(tmp, "old_dpomdp_format.py").write_text(old.stdout)
            plain = Path(tmp, "box.dpomdp")
            import gzip

            plain.write_bytes(gzip.decompress(path.read_bytes()))
            code_old = (
                f"import sys, time; sys.path.insert(0, {tmp!r}); "
                "from old_dpomdp_format import read_dpomdp; t = time.perf_counter(); "
                f"read_dpomdp({str(plain)!r}, horizon=2); print(time.perf_counter() - t)"
            )
            cases.append(("Fraction reader (66f63c1)", code_old))
        for label, code in cases:
            try:
                res = subprocess.run(
                    [sys.executable, "-c", code],
                    cwd=REPO,
                    capture_output=True,
                    text=True,
                    timeout=timeout,
                )
                out.append({"reader": label, "seconds": float(res.stdout.strip().splitlines()[-1])})
            except (subprocess.TimeoutExpired, ValueError, IndexError):
                out.append({"reader": label, "seconds": None, "timeout": timeout})
    return out


def _fmt(x, digits=9) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def render(rows: list[Row], ablation: list[dict], readers: list[dict], timeout: float) -> str:
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    lines = [
        "# MADP benchmark suite: exact optimum vs MADP's published optimal values",
        f"# {platform.node()} ({os.cpu_count()} CPUs, load {load} before the run), "
        f"Python {platform.python_version()}; per-solve limit {timeout:g} s",
        "# value: the returned policy's value (exact: evaluated in Fractions); seconds include",
        "# reading the file; 'timeout' = not finished within the limit (the next horizons are",
        "# not tried).",
        "",
        f"{'problem':<20} {'discount':>10} {'h':>3} {'published':>14} {'ours':>16} "
        f"{'|diff|':>9} {'exact':>5} {'seconds':>8}",
    ]
    for r in rows:
        if r.status != "ok":
            lines.append(
                f"{r.problem:<20} {r.discount:>10.8g} {r.horizon:>3} {_fmt(r.published, 12):>14} "
                f"{r.status[:40]:>16}        -     - {r.seconds:>8.1f}"
            )
            continue
        lines.append(
            f"{r.problem:<20} {r.discount:>10.8g} {r.horizon:>3} {_fmt(r.published, 12):>14} "
            f"{r.value:>16.10f} {_fmt(r.difference, 2):>9} {'yes' if r.exact else 'no':>5} "
            f"{r.seconds:>8.2f}"
        )
    lines += ["", f"# largest horizon finished within {timeout:g} s, per problem and discount"]
    best: dict = {}
    for r in rows:
        if r.status == "ok":
            best[(r.problem, r.discount)] = max(best.get((r.problem, r.discount), 0), r.horizon)
        else:
            best.setdefault((r.problem, r.discount), 0)
    for (p, g), h in best.items():
        lines.append(f"{p:<20} {g:>10.8g}  h <= {h}")
    checked = [r for r in rows if r.status == "ok" and r.published is not None]
    worst = max((r.difference for r in checked), default=0.0)
    lines.append(f"# {len(checked)} values with a published optimum; largest |diff| {worst:.2g}")
    lines += ["", "# ablation: which idea gave which factor (same run, same machine)"]
    for prob in sorted({a["problem"] for a in ablation}):
        recs = [a for a in ablation if a["problem"] == prob]
        prev = None
        for a in recs:
            sec = a.get("seconds")
            done = "error" not in a and not a.get("timeout")
            cell = f"{sec:.2f} s" if done else f"> {timeout:g} s (not finished)"
            factor = f"x{prev / sec:.1f}" if done and prev else ""
            lines.append(f"{prob} h={a['horizon']}  {a['variant']:<42} {cell:>24} {factor}")
            prev = sec if done else None
    lines += ["", "# reading boxPushingUAI07 (172 KB)"]
    for rd in readers:
        sec = rd["seconds"]
        cell = f"> {rd['timeout']:g} s" if sec is None else f"{sec:.2f} s"
        lines.append(f"{rd['reader']:<28} {cell}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--max-horizon", type=int, default=8)
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    parser.add_argument("--replace", action="store_true")
    args = parser.parse_args(argv)
    json_path = args.output.with_suffix(".json")
    for p in (args.output, json_path):
        if p.exists() and not args.replace:
            print(f"{p} exists; pass --replace to overwrite it", file=sys.stderr)
            return 2
    readers = reader_times(max(args.timeout, 120))
    ablation = run_ablation(args.timeout)
    rows = run_suite(args.timeout, args.max_horizon)
    text = render(rows, ablation, readers, args.timeout)
    record = {
        "rows": [asdict(r) for r in rows],
        "ablation": ablation,
        "readers": readers,
        "timeout": args.timeout,
    }
    write_text_atomic(args.output, text)
    write_text_atomic(json_path, json.dumps(record, indent=1) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
