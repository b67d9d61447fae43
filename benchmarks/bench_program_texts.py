"""Time and peak memory of the assemblers on pathological program texts.

Each case assembles one text through :func:`gpuemu.loader.load` and formats the
``ProgramError`` as ``gpuemu check`` prints it, in a fresh process, with a time limit. The
peak memory is the growth of the resident set, or, when that is below 64 MB (small peaks fit
in memory the imports left behind), the peak that ``tracemalloc`` sees in a second run. The
cases:

* ``invalid``: one line of 10^4 characters no language accepts (``@``), in every language;
* ``nul``: 10^5 NUL bytes after the header, in every language;
* ``statements``: 10^5 short statements (``nop();``, ``clamp_color_sum();``, ``MOV r0, r1;``,
  ``MOV R0, R1;``, ``MOV t, t;``), in every language.

Lexing and reporting should be linear: the figures grow by about 10x from 10^4 to 10^5.

Run ``python benchmarks/bench_program_texts.py [case ...]`` (prints a table), or
``pytest -m benchmark benchmarks/bench_program_texts.py -s``.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

HEADERS = {"vp": "!!VP1.0", "ts": "!!TS1.0", "rc": "!!RC1.0", "afs": "!!ATIfs1.0",
           "arbfp": "!!ARBfp1.0"}


def text_of(case: str, lang: str, n: int) -> str:
    """The program text of one case."""
    head = HEADERS[lang]
    if case == "invalid":
        return f"{head}\n" + "@" * n + "\n"
    if case == "nul":
        return head + "\0" * n
    if case == "statements":
        body = {
            "vp": "MOV R0, R1;\n" * n + "MOV o[HPOS], R0;\nEND\n",
            "ts": "nop();\n" * n,
            "rc": "clamp_color_sum();\n" * n + "out.rgb = tex0;\n",
            "afs": "StartOutputPass;\n" + "MOV r0, r1;\n" * n + "EndPass;\n",
            "arbfp": "TEMP t;\n" + "MOV t, t;\n" * n + "END\n",
        }[lang]
        return f"{head}\n{body}"
    raise ValueError(case)


_CHILD = r"""
import sys, time
sys.path[:0] = {path!r}
from gpuemu.diagnostics import ProgramError
from gpuemu.loader import load
import gpuemu.vp, gpuemu.ts, gpuemu.rc, gpuemu.afs, gpuemu.arbfp
sys.path.insert(0, {here!r})
from bench_program_texts import text_of
text = text_of({case!r}, {lang!r}, {n!r})

def rss(field):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field):
                return int(line.split()[1]) * 1024
# Peak memory from here on: reset the high-water mark the imports left (Linux).
try:
    with open("/proc/self/clear_refs", "w") as fh:
        fh.write("5")
except OSError:
    pass
before = rss("VmRSS:")
t0 = time.perf_counter()
try:
    load(text)
    shown = ""
except ProgramError as exc:
    shown = str(exc)
dt = time.perf_counter() - t0
grown = rss("VmHWM:") - before
traced = 0
if grown < 64 * 2**20:
    # too small for the resident set to show: trace the allocations of a second run
    import tracemalloc
    tracemalloc.start()
    try:
        load(text)
    except ProgramError as exc:
        str(exc)
    traced = tracemalloc.get_traced_memory()[1]
print(dt, max(grown, traced), shown.count(": error: "), len(shown))
"""


def run_case(case: str, lang: str, n: int, timeout: float = 60.0) -> dict:
    """Run one case in a child process; ``seconds`` is None when it ran out of time."""
    here = os.path.dirname(os.path.abspath(__file__))
    # BENCH_GPUEMU: another gpuemu tree to measure (e.g. an export of an older commit).
    path = [os.environ["BENCH_GPUEMU"]] if os.environ.get("BENCH_GPUEMU") else []
    code = _CHILD.format(here=here, case=case, lang=lang, n=n, path=path)
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    peak = 0
    while proc.poll() is None and time.perf_counter() - t0 < timeout:
        try:
            with open(f"/proc/{proc.pid}/status") as fh:
                for line in fh:
                    if line.startswith("VmHWM:"):
                        peak = max(peak, int(line.split()[1]) * 1024)
        except OSError:
            pass
        time.sleep(0.05)
    if proc.poll() is None:
        proc.kill()
        proc.wait()
        return {"seconds": None, "peak_bytes": peak, "errors_shown": None, "chars": None,
                "failure": f"over {timeout:.0f} s"}
    out, err = proc.communicate()
    if proc.returncode != 0:
        last = err.strip().splitlines()[-1] if err.strip() else f"exit {proc.returncode}"
        return {"seconds": None, "peak_bytes": peak, "errors_shown": None, "chars": None,
                "failure": last}
    dt, mem, nerr, nchars = out.split()
    return {"seconds": float(dt), "peak_bytes": int(mem), "errors_shown": int(nerr),
            "chars": int(nchars), "failure": None}


CASES = (("invalid", 10_000), ("nul", 100_000), ("statements", 10_000),
         ("statements", 100_000))


@pytest.mark.benchmark
@pytest.mark.parametrize("case,n", CASES)
@pytest.mark.parametrize("lang", list(HEADERS))
def test_bench_pathological_texts(case, n, lang):
    r = run_case(case, lang, n)
    print(f"{case} n={n} {lang}: {r}")
    assert r["failure"] is None
    # linear work: well under a second per 10^5 characters on one core
    assert r["seconds"] < 10.0
    assert r["peak_bytes"] < 400 * 2**20


def main(argv) -> None:
    wanted = set(argv) or {c for c, _ in CASES}
    timeout = float(os.environ.get("BENCH_TIMEOUT", "60"))
    print(f"{'case':<12}{'n':>8} {'lang':<6}{'seconds':>9}{'peak MB':>9}{'shown':>7}")
    for case, n in CASES:
        if case not in wanted:
            continue
        for lang in HEADERS:
            r = run_case(case, lang, n, timeout)
            sec = f"{r['seconds']:.2f}" if r["seconds"] is not None else r["failure"]
            print(f"{case:<12}{n:>8} {lang:<6}{sec:>9}{r['peak_bytes'] / 2**20:>9.1f}"
                  f"{r['errors_shown'] if r['errors_shown'] is not None else '-':>7}",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
