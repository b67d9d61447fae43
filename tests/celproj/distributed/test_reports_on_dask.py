"""The error-vs-time sweep and the stability suite on a LocalCluster of 2 worker processes:
the same rows in the same order as in one process, so the CSV, plot and report are the same
bytes (the measured times, which differ between any two runs, set to the same values first);
a failing setting reported with its error while the rest finish."""
import csv
import io

import pytest

from celproj.reports import error_vs_time as evt
from celproj.reports import stability as st

pytest.importorskip("dask.distributed")

# Two references (16 and 8 px) shared by three settings; a bad table size that raises.
SWEEP = [evt.Setting("geforce3", 16, 32, "hardware", 16), evt.Setting("float", size=16),
         evt.Setting("radeon8500", 8, 32, "hardware", 8),
         evt.Setting("geforce3", 12, 32, "hardware", 8)]


def _fixed_times(rows):
    """The rows with every measured time replaced by a value of the row's position."""
    out = []
    for i, r in enumerate(rows):
        r = dict(r)
        for k in evt.TIME_COLUMNS:
            if k in r:
                r[k] = 0.001 * (i + 1) if k != "time_saved" else "fixed"
        out.append(r)
    return out


def _outputs(rows, where):
    evt.write_outputs(_fixed_times(rows), where, mesh="box:2", command="test")
    return {n: (where / n).read_bytes() for n in ("results.csv", "error_vs_time.png",
                                                   "report.md")}


def test_sweep_same_bytes_with_and_without_a_cluster(client, tmp_path):
    msgs, here = [], []
    alone = evt.run_sweep("box:2", SWEEP, repeats=1, accounting=False, log=here.append)
    # one reference per image size (16 and 8 px), shared by the settings of that size
    refs = [m for m in here if "] references: " in m]
    assert [m.split(":")[1].strip() for m in refs] == ["reference ea 16x16", "reference ea 8x8"]
    spread = evt.run_sweep("box:2", SWEEP, repeats=1, accounting=False, client=client,
                           log=msgs.append)
    assert [r["label"] for r in spread] == [s.label() for s in SWEEP]
    for a, b in zip(alone, spread):
        for k in evt.CSV_COLUMNS:
            if k not in evt.TIME_COLUMNS:
                assert a.get(k) == b.get(k), (a["label"], k)
    # the errors are real figures: the float path is closer to the reference than RGBA8
    assert 0 < spread[1]["rmse"] < spread[0]["rmse"] < 0.2
    # the bad setting failed with its error; the others finished
    bad = evt.failed(spread)
    assert [r["label"] for r in bad] == ["geforce3 8px table 12 min 32"]
    assert "RenderError" in bad[0]["error"] and "power of two" in bad[0]["error"]
    assert len(evt.succeeded(spread)) == 3
    # progress: tasks done / total, one line per setting
    prog = [m for m in msgs if m.startswith("[")]
    assert [m.split("]")[0] for m in prog] == ["[1/4", "[2/4", "[3/4", "[4/4"]
    assert sum("FAILED" in m for m in prog) == 1
    a = _outputs(alone, tmp_path / "alone")
    b = _outputs(spread, tmp_path / "spread")
    for name in a:
        assert a[name] == b[name], name
    md = a["report.md"].decode()
    assert "## Failed settings" in md and "geforce3 8px table 12 min 32 | RenderError" in md
    # the failed row is in the CSV with its error, and the figures of the others
    back = list(csv.DictReader(io.StringIO(a["results.csv"].decode())))
    assert [r["error"] != "" for r in back] == [False, False, False, True]


def test_stability_same_bytes_with_and_without_a_cluster(client, tmp_path):
    names = ["equal_scalars", "parallel_faces"]
    kw = dict(size=16, names=names, paths=("float", "geforce3"), accounting=False)
    ra = st.stability_report(tmp_path / "a", **kw)
    rb = st.stability_report(tmp_path / "b", client=client, **kw)
    assert [(r["case"], r["path"]) for r in ra] == [(r["case"], r["path"]) for r in rb] == \
        [(n, p) for n in st.case_names() if n in names for p in ("reference", "float", "geforce3")]
    assert all(r["ok"] for r in rb)
    for name in ["stability.md"] + [f"stability_{n}.png" for n in names]:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name

    def no_times(p):
        rows = list(csv.DictReader(io.StringIO(p.read_text(encoding="utf-8"))))
        return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]
    assert no_times(tmp_path / "a" / "stability.csv") == no_times(tmp_path / "b" /
                                                                  "stability.csv")


def test_stability_failed_task_is_reported(tmp_path):
    # an unknown path raises in its task: that row says so, the rest of the case finishes
    msgs = []
    rows = st.stability_report(tmp_path, size=16, names=["equal_scalars"],
                               paths=("float", "nope"), accounting=False, log=msgs.append)
    by = {r["path"]: r for r in rows}
    assert by["float"]["ok"] and by["reference"]["ok"]
    assert not by["nope"]["ok"] and by["nope"]["note"].startswith("FAILED: RenderError")
    assert "unknown path 'nope'" in by["nope"]["note"]
    md = (tmp_path / "stability.md").read_text()
    assert "## Failed tasks" in md and "| equal_scalars | nope | RenderError" in md
    assert (tmp_path / "stability_equal_scalars.png").stat().st_size > 100
    assert any(m.startswith("[2/2] renders") or m.startswith("[1/2] renders") for m in msgs)


def test_worker_killed_during_a_sweep(client):
    # SIGKILL one worker as soon as the first setting is done: the tasks it was running are
    # resubmitted (or, had they kept killing workers, reported); no row is lost, and every row
    # that finished has the figures of the one-process sweep
    import os
    import signal

    sweep = SWEEP[:3] + [evt.Setting("float", size=8), evt.Setting("geforce3", 8, 8,
                                                                   "hardware", 8)]
    alone = evt.run_sweep("box:2", sweep, repeats=1, accounting=False)
    pids = client.run(os.getpid)
    killed = []

    def log(msg):
        if msg.startswith("[1/") and not killed:
            pid = sorted(pids.values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
    rows = evt.run_sweep("box:2", sweep, repeats=1, accounting=False, client=client, log=log)
    assert killed
    assert [r["label"] for r in rows] == [s.label() for s in sweep]
    for a, b in zip(alone, rows):
        if b.get("error"):
            assert "KilledWorker" in b["error"], b["error"]
            continue
        for k in ("rmse", "max", "p99", "rmse_a", "fragments"):
            assert a[k] == b[k], (a["label"], k)
    client.wait_for_workers(2, timeout=60)                   # the nanny restarted it
