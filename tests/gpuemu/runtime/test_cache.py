"""gpuemu.runtime (cache, lanes). KernelCache: build on first request, reuse after, forget on clear."""
from __future__ import annotations

import threading

from gpuemu.runtime import KernelCache


def test_builds_once_per_key_and_returns_the_cached_object():
    cache = KernelCache()
    builds = []

    def build(tag):
        builds.append(tag)
        return object()

    a = cache.get(("k", 1), lambda: build("a"))
    b = cache.get(("k", 1), lambda: build("b"))
    c = cache.get(("k", 2), lambda: build("c"))
    assert a is b and c is not a
    assert builds == ["a", "c"]
    assert len(cache) == 2


def test_clear_forgets_every_kernel():
    cache = KernelCache()
    first = cache.get("k", object)
    cache.clear()
    assert len(cache) == 0
    assert cache.get("k", object) is not first


def test_a_build_does_not_hold_the_lock():
    # While one key is being built, another thread gets a different key's kernel.
    cache = KernelCache()
    cache.get("ready", lambda: "ready-kernel")
    started, release = threading.Event(), threading.Event()
    seen = []

    def slow_build():
        started.set()
        assert release.wait(5.0)
        return "slow-kernel"

    worker = threading.Thread(target=lambda: seen.append(cache.get("slow", slow_build)))
    worker.start()
    assert started.wait(5.0)
    assert cache.get("ready", lambda: "rebuilt") == "ready-kernel"
    release.set()
    worker.join(5.0)
    assert seen == ["slow-kernel"]
    assert cache.get("slow", lambda: "rebuilt") == "slow-kernel"


# ---------------------------------------------------------------------------------------------
# the on-disk cache

import json
import logging
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from gpuemu.runtime import cache as kc
from gpuemu.runtime import lanes

# A generated kernel whose value depends on a global constant (frozen into the machine code)
# and on a gpuemu function it calls: what the disk cache must key correctly.
_SOURCE = "def k(x, out):\n    for i in range(x.shape[0]):\n        out[i] = add_s(x[i], C)\n"

_CHILD = r"""
import json, sys
import numpy as np
from gpuemu import runtime as kc
from gpuemu.vp import ops
c = np.float32(sys.argv[1])
fn = kc.jit_generated(%r, "k", {"add_s": ops.add_s, "C": c}, "test", fastmath=False)
x = np.array([1.0, 2.5, -3.0], np.float32)
out = np.empty(3, np.float32)
fn(x, out)
print(json.dumps({"out": out.tolist(), "hits": sum(fn.stats.cache_hits.values()),
                  "misses": sum(fn.stats.cache_misses.values()), "dir": kc.version_dir()}))
""" % _SOURCE


def _child(cache: str, c: float, **env):
    e = dict(os.environ, GPUEMU_CACHE_DIR=cache, **env)
    e.pop("GPUEMU_CACHE", None)
    e.update(env)
    res = subprocess.run([sys.executable, "-c", _CHILD, repr(c)], env=e, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.fixture
def fresh_state(monkeypatch):
    monkeypatch.delenv("GPUEMU_CACHE", raising=False)
    kc._reset_for_tests()
    yield monkeypatch
    kc._reset_for_tests()


def _same_version(cache: str, c: float, first: dict) -> dict:
    """Run the child again; if gpuemu's code changed in between (a new version directory,
    as when someone edits the checkout meanwhile), start over in a fresh directory."""
    for attempt in range(3):
        second = _child(cache, c)
        if second["dir"] == first["dir"]:
            return first, second
        cache = cache + "x"
        first = _child(cache, c)
    pytest.skip("gpuemu's sources kept changing during the test")


def test_second_process_loads_the_kernel_and_a_new_constant_is_a_new_kernel(tmp_path):
    cache = str(tmp_path / "c")
    first = _child(cache, 0.5)
    assert first["out"] == [1.5, 3.0, -2.5]          # x + 0.5, exact in float32
    assert (first["hits"], first["misses"]) == (0, 1)
    assert first["dir"].startswith(cache + os.sep + "v")
    first, second = _same_version(cache, 0.5, first)
    assert (second["hits"], second["misses"]) == (1, 0)
    assert second["out"] == first["out"]
    # The same source with another value of the global C must not reuse the kernel.
    third = _child(os.path.dirname(first["dir"]), 0.25)
    assert third["out"] == [1.25, 2.75, -2.75]
    assert (third["hits"], third["misses"]) == (0, 1)
    if third["dir"] == first["dir"]:
        gen = sorted(os.listdir(os.path.join(first["dir"], "generated")))
        assert len(gen) == 2 and all(g.startswith("test_") and g.endswith(".py") for g in gen)


def test_two_processes_at_once_then_a_third_hits(tmp_path):
    cache = str(tmp_path / "c")
    env = dict(os.environ, GPUEMU_CACHE_DIR=cache)
    env.pop("GPUEMU_CACHE", None)
    procs = [subprocess.Popen([sys.executable, "-c", _CHILD, "0.5"], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    for out, _ in outs:
        assert json.loads(out.strip().splitlines()[-1])["out"] == [1.5, 3.0, -2.5]
    first = json.loads(outs[0][0].strip().splitlines()[-1])
    _, third = _same_version(cache, 0.5, first)
    assert (third["hits"], third["misses"]) == (1, 0)
    leftovers = [f for _, _, fs in os.walk(cache) for f in fs if ".tmp" in f]
    assert leftovers == []


def test_damaged_cache_file_is_a_miss(tmp_path):
    cache = str(tmp_path / "c")
    first = _child(cache, 0.5)
    for dirpath, _, files in os.walk(first["dir"]):
        for f in files:
            if f.endswith(".nbc"):
                with open(os.path.join(dirpath, f), "wb") as fh:
                    fh.write(b"not a pickle")
    again = _child(cache, 0.5)
    assert again["out"] == [1.5, 3.0, -2.5]
    assert again["misses"] == 1 and again["hits"] == 0


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs POSIX permissions and a non-root user")
def test_read_only_directory_falls_back_to_memory(tmp_path, fresh_state, caplog):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    fresh_state.setenv("GPUEMU_CACHE_DIR", str(ro / "sub"))
    from gpuemu.vp import ops
    with caplog.at_level(logging.INFO, logger="gpuemu.kernel_cache"):
        fn = kc.jit_generated(_SOURCE, "k", {"add_s": ops.add_s, "C": np.float32(2)}, "test",
                              fastmath=False)
    out = np.empty(1, np.float32)
    fn(np.array([1.0], np.float32), out)
    assert out[0] == 3.0
    assert kc.version_dir() is None
    assert "cache off" in caplog.text


def test_unwritable_root_falls_back(tmp_path, fresh_state, caplog):
    # A regular file where the directory should be: cannot be created, whoever runs this.
    blocker = tmp_path / "file"
    blocker.write_text("x")
    fresh_state.setenv("GPUEMU_CACHE_DIR", str(blocker / "cache"))
    with caplog.at_level(logging.INFO, logger="gpuemu.kernel_cache"):
        assert kc.version_dir() is None
    assert "cache off" in caplog.text
    from gpuemu.vp import ops
    fn = kc.jit_generated(_SOURCE, "k", {"add_s": ops.add_s, "C": np.float32(1)}, "test",
                          fastmath=False)
    out = np.empty(1, np.float32)
    fn(np.array([1.0], np.float32), out)
    assert out[0] == 2.0


def test_cache_dir_rules(fresh_state):
    fresh_state.delenv("GPUEMU_CACHE_DIR", raising=False)
    fresh_state.setenv("NUMBA_CACHE_DIR", "/some/where")
    assert kc.cache_dir() == os.path.join("/some/where", "gpuemu")
    fresh_state.setenv("GPUEMU_CACHE_DIR", "/else/where")
    assert kc.cache_dir() == "/else/where"
    fresh_state.setenv("GPUEMU_CACHE", "0")
    assert kc.cache_dir() is None
    assert kc.version_dir() is None
    fresh_state.delenv("GPUEMU_CACHE")
    fresh_state.delenv("GPUEMU_CACHE_DIR")
    fresh_state.delenv("NUMBA_CACHE_DIR")
    if sys.platform.startswith("linux"):
        fresh_state.setenv("XDG_CACHE_HOME", "/xdg")
        assert kc.cache_dir() == "/xdg/gpuemu"


def test_old_versions_are_pruned(tmp_path, fresh_state):
    root = tmp_path / "c"
    for i in range(5):
        d = root / f"v{i:020d}"
        d.mkdir(parents=True)
        os.utime(d, (1000 + i, 1000 + i))
    fresh_state.setenv("GPUEMU_CACHE_DIR", str(root))
    vd = kc.version_dir()
    left = sorted(os.listdir(root))
    # this version plus the KEEP_VERSIONS - 1 most recent others
    assert os.path.basename(vd) in left
    assert sorted(set(left) - {os.path.basename(vd)}) == [f"v{i:020d}" for i in (3, 4)]


def test_fingerprint():
    from gpuemu.vp import ops
    assert kc.fingerprint(np.float32(1)) != kc.fingerprint(np.float32(2))
    assert kc.fingerprint(np.float32(0.0)) != kc.fingerprint(np.float32(-0.0))
    assert kc.fingerprint(np.arange(3)) != kc.fingerprint(np.arange(3) + 1)
    assert kc.fingerprint(ops.add_s) == kc.fingerprint(ops.add_s)
    assert kc.fingerprint(ops.add_s) != kc.fingerprint(ops.mul_s)
    assert kc.fingerprint(np) == ("module", "numpy")
    assert kc.fingerprint(object()) is None
    assert kc.fingerprint((1, object())) is None


def test_unfingerprintable_global_is_compiled_in_memory(tmp_path, fresh_state):
    fresh_state.setenv("GPUEMU_CACHE_DIR", str(tmp_path / "c"))

    class Opaque:
        pass

    src = "def k(x):\n    return x + 1\n"
    fn = kc.jit_generated(src, "k", {"O": Opaque()}, "test", fastmath=False)
    assert fn(1) == 2
    assert not os.path.exists(os.path.join(kc.version_dir(), "generated"))


def test_jit_rejects_cache_option():
    with pytest.raises(TypeError):
        kc.jit(cache=True)


_PKG_CHILD = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from pkgx.b import k
from gpuemu import runtime as kc
print(json.dumps({"value": int(k(1)), "hits": sum(k.stats.cache_hits.values()),
                  "dir": kc.version_dir()}))
"""


def test_kernel_of_another_package_sees_edits_to_its_callees_in_other_files(tmp_path):
    # Numba's own file cache would load the stale kernel here: b.py is unchanged, a.py (which
    # b's kernel calls) is not. jit() keys such kernels by the whole package's sources.
    src = tmp_path / "src"
    (src / "pkgx").mkdir(parents=True)
    (src / "pkgx" / "__init__.py").write_text("")
    (src / "pkgx" / "a.py").write_text(
        "import numba\n\n@numba.njit\ndef helper(x):\n    return x + 1\n")
    (src / "pkgx" / "b.py").write_text(
        "from gpuemu.runtime import jit\nfrom .a import helper\n\n"
        "@jit()\ndef k(x):\n    return helper(x)\n")
    env = dict(os.environ, GPUEMU_CACHE_DIR=str(tmp_path / "c"))
    env.pop("GPUEMU_CACHE", None)

    def run():
        res = subprocess.run([sys.executable, "-c", _PKG_CHILD, str(src)], env=env,
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        return json.loads(res.stdout.strip().splitlines()[-1])

    first = run()
    assert first["value"] == 2 and first["hits"] == 0
    second = run()
    if second["dir"] == first["dir"]:
        assert second["value"] == 2 and second["hits"] == 1
    (src / "pkgx" / "a.py").write_text(
        "import numba\n\n@numba.njit\ndef helper(x):\n    return x + 2\n")
    third = run()
    assert third["value"] == 3 and third["hits"] == 0


# ---------------------------------------------------------------------------------------------
# lanes on several threads


def test_lane_chunks_cover_every_lane_once():
    assert lanes.lane_chunks(10, threads=4, min_lanes=100) == [(0, 10)]
    assert lanes.lane_chunks(0, threads=4, min_lanes=1) == [(0, 0)]
    for n, t, m in ((100, 3, 10), (7, 8, 1), (65536, 2, 32768), (65535, 2, 32768)):
        ch = lanes.lane_chunks(n, threads=t, min_lanes=m)
        assert ch[0][0] == 0 and ch[-1][1] == n
        assert all(a[1] == b[0] for a, b in zip(ch, ch[1:]))
        assert len(ch) == max(1, min(t, n // m))
        assert all(b - a >= m for a, b in ch) or len(ch) == 1


def test_run_lanes_calls_every_chunk_and_raises_errors():
    seen = []
    lanes.run_lanes(lambda a, b: seen.append((a, b)), 100, threads=4, min_lanes=10)
    assert sorted(seen) == lanes.lane_chunks(100, 4, 10) and len(seen) == 4

    def boom(a, b):
        if a > 0:
            raise RuntimeError("chunk failed")

    with pytest.raises(RuntimeError, match="chunk failed"):
        lanes.run_lanes(boom, 100, threads=4, min_lanes=10)


def test_thread_count_from_environment(monkeypatch):
    monkeypatch.setenv("GPUEMU_THREADS", "3")
    assert lanes.thread_count() == 3
    monkeypatch.setenv("GPUEMU_THREADS", "0")
    assert lanes.thread_count() == 1
    monkeypatch.setenv("GPUEMU_THREADS", "many")
    assert lanes.thread_count() == 1


def _bits(d):
    return {k: np.asarray(v).view(np.uint8).tobytes() for k, v in d.items()}


def test_threaded_kernels_give_the_bits_of_one_thread(monkeypatch):
    # The vp, ts, rc and interpolation kernels split their lanes over threads; with tiny
    # chunks (5 lanes, 3 threads) every result must equal the one-thread result bit for bit.
    from gpuemu import programs, rc, ts, vp
    from gpuemu.pipeline import raster
    from celproj.projection.mintex import make_min_texture
    from tests.gpuemu.ts.helpers import ramp_3d

    rng = np.random.default_rng(7)
    n = 101
    vprog = vp.assemble(programs.read("weiler2002/cellproj.vp"), "weiler2002/cellproj.vp")
    vin = {"OPOS": rng.normal(size=(n, 4)), "COL0": rng.random((n, 4)),
           "TEX0": rng.random((n, 4))}
    params = rng.normal(size=(96, 4)).astype(np.float32)
    shader = ts.TextureShader(ts.assemble(programs.read("weiler2002/cellproj_geforce3.ts"),
                                          "cellproj_geforce3.ts").program)
    tex = {0: make_min_texture(8), 3: ramp_3d(8)}
    tcs = {u: rng.uniform(-0.2, 1.2, (n, 4)).astype(np.float32) for u in range(4)}
    comb = rc.assemble(programs.read("weiler2002/cellproj_geforce3.rc"), "cellproj_geforce3.rc")
    regs = {"col0": rng.random((n, 4)).astype(np.float32),
            "col1": rng.random((n, 4)).astype(np.float32),
            "tex3": rng.uniform(-1.5, 1.5, (n, 4)).astype(np.float32)}
    bary = rng.random((n, 3))
    tri = rng.integers(0, 9, n)
    inv_w = rng.random((9, 3)) + 0.5
    values = rng.normal(size=(9, 3, 4)).astype(np.float32)
    xw = rng.uniform(-5, 45, (60, 3)).astype(np.float32)      # 60 triangles, some degenerate
    yw = rng.uniform(-5, 35, (60, 3)).astype(np.float32)
    xw[5] = xw[5, 0]

    def run_all():
        out = {f"vp{k}": v for k, v in
               vprog.run(vin, params.copy(), engine="numba",
                         outputs=("HPOS", "TEX0", "TEX1", "TEX2", "TEX3", "COL0")).items()}
        r = shader.run(tcs, tex, engine="numba", outputs=(3,))
        out["ts_rgba3"] = r.rgba[3]
        out.update({f"ts_sh{u}": v for u, v in r.shader.items()})
        out["rc"] = comb.run(regs, precision="hardware", engine="numba")
        p = raster.perspective_weights(bary, tri, inv_w)
        out["p"] = p
        out["interp"] = raster.interpolate_weighted(p, tri, values)
        rr = raster.rasterize(xw, yw, 40, 30)
        out.update(rx=rr.x, ry=rr.y, rtri=rr.tri, rbary=rr.bary)
        return _bits(out)

    monkeypatch.setenv("GPUEMU_THREADS", "1")
    one = run_all()
    monkeypatch.setenv("GPUEMU_THREADS", "3")
    monkeypatch.setattr(lanes, "MIN_LANES_PER_THREAD", 5)
    monkeypatch.setattr(raster, "MIN_TRIANGLES_PER_THREAD", 5)
    seen = []
    real = lanes.lane_chunks
    monkeypatch.setattr(lanes, "lane_chunks", lambda *a, **k: seen.append(real(*a, **k)) or seen[-1])
    many = run_all()
    assert seen and all(len(c) == 3 for c in seen)        # every kernel did split
    assert one.keys() == many.keys()
    assert all(one[k] == many[k] for k in one), [k for k in one if one[k] != many[k]]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_run_lanes_in_a_forked_child():
    # The pool exists in the parent; the child must not wait for the parent's threads.
    import warnings
    lanes.run_lanes(lambda a, b: None, 100, threads=2, min_lanes=10)
    with warnings.catch_warnings():   # Python >= 3.12 warns about fork with threads running
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:                      # child: exit 0 only if the chunks all ran
        seen = []
        try:
            lanes.run_lanes(lambda a, b: seen.append(a), 100, threads=2, min_lanes=10)
            os._exit(0 if sorted(seen) == [0, 50] else 1)
        except BaseException:
            os._exit(2)
    for _ in range(200):
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        import time
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("run_lanes hung in a forked child")
    assert os.waitstatus_to_exitcode(status) == 0


@pytest.mark.skipif(not hasattr(__import__("signal"), "pthread_sigmask"),
                    reason="needs pthread_sigmask")
def test_lane_threads_leave_ctrl_c_to_the_main_thread():
    # SIGINT delivered to a lane thread would not interrupt the main thread's blocking read
    # of a terminal (gpuemu debug): the lane threads block it, the main thread does not
    import signal
    import threading

    from gpuemu.runtime.lanes import run_lanes

    seen = {}

    def call(a, b):
        seen[threading.current_thread().name] = signal.SIGINT in signal.pthread_sigmask(
            signal.SIG_BLOCK, [])

    run_lanes(call, 4, threads=4, min_lanes=1)
    main = threading.current_thread().name
    assert seen.pop(main) is False
    assert seen and all(seen.values()), seen          # every lane thread (a thread may run two)
