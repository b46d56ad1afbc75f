"""The kernels' compilation cache: keyed to every kernel source, so no edit runs stale code."""

import importlib
import inspect
import json
import os
import pkgutil
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numba
import pytest

import gear_vibration_sim
from gear_vibration_sim import compiled

_PROBE = """
import json, sys
import numpy as np
import gear_vibration_sim
from gear_vibration_sim import integrate, model
p = model.parameter_vector("torsional", damping_ratio=0.1, mean_force=1.0, error_amplitude=0.0,
                           backlash=0.5, excitation_frequency=1.0)
x = np.zeros(7)
integrate.run_steps(x, p, model.kernel_tables(np.ones(4), np.zeros(4)), np.zeros(0), 0.05, 200,
                    None)
print(json.dumps({"file": gear_vibration_sim.__file__, "dte": x[model.P]}))
"""


def _kernel_modules():
    """Every module of the package outside ros/ (which needs rclpy)."""
    for info in pkgutil.walk_packages(gear_vibration_sim.__path__, "gear_vibration_sim."):
        if ".ros" not in info.name and not info.name.endswith("__main__"):
            yield importlib.import_module(info.name)


def test_every_kernel_is_defined_in_a_hashed_source():
    """A kernel in a file outside KERNEL_SOURCES would be cached against its own file only."""
    files = {str(compiled.PACKAGE_DIR / name) for name in compiled.KERNEL_SOURCES}
    found = set()
    for module in _kernel_modules():
        for value in vars(module).values():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                found.add(os.path.realpath(inspect.getfile(value.py_func)))
    assert found and found <= {os.path.realpath(f) for f in files}, found
    assert len(found) >= 4   # compiled, model, rk4, integrate, analysis/lyapunov define kernels


def _probe(package_root: Path, cache: Path, **env) -> dict:
    """Run :data:`_PROBE` on the copy at ``package_root`` (``-S``: without the site hooks, so
    the editable install's finder does not import the worktree instead)."""
    paths = [str(package_root)] + sorted({sysconfig.get_paths()[k]
                                          for k in ("purelib", "platlib")})
    run_env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths), NUMBA_CACHE_DIR=str(cache),
                   NUMBA_DEBUG_CACHE="1", **env)
    res = subprocess.run([sys.executable, "-S", "-c", _PROBE], env=run_env, cwd=package_root,
                         capture_output=True, text=True, check=True, timeout=600)
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["log"] = res.stdout
    return out


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="needs compilation")
def test_an_edit_of_model_py_recompiles_the_kernels_of_the_other_modules(tmp_path):
    """integrate.run_steps compiles model's equations in; with numba's own per-file check an
    edit of model.py would leave it stale. Here it recompiles: the compiled result follows the
    edited source (== its plain-Python run) without deleting any cache."""
    root = tmp_path / "copy"
    shutil.copytree(compiled.PACKAGE_DIR, root / "gear_vibration_sim",
                    ignore=shutil.ignore_patterns("__pycache__"))
    cache = tmp_path / "cache"
    first = _probe(root, cache)
    assert first["file"].startswith(str(root))
    again = _probe(root, cache)
    assert again["dte"] == first["dte"] and "data loaded" in again["log"]   # a cache hit
    source = root / "gear_vibration_sim" / "model.py"
    text = source.read_text()
    assert text.count("    drive = forcing - w") == 1
    source.write_text(text.replace("    drive = forcing - w", "    drive = 2.0 * forcing - w"))
    edited = _probe(root, cache)
    plain = _probe(root, cache, NUMBA_DISABLE_JIT="1")
    assert edited["dte"] != first["dte"]
    assert edited["dte"] == pytest.approx(plain["dte"], rel=1e-12)


_AHEAD_PROBE = """
import json
import numpy as np
from gear_vibration_sim import integrate, model, params, sensor
from gear_vibration_sim.analysis import bifurcation, lyapunov
rows = integrate.Stepper(params.defaults()).advance(64)
model.kernel_tables(np.ones(4), np.zeros(4), np.ones((2, 4)), np.ones((2, 4)))  # a live fault's
cfg = params.updated(params.defaults(), {"parameter_set": "dimensionless"})
settings = bifurcation.SweepSettings(transient_periods=2, record_periods=2,
                                     lyapunov_periods=2, lyapunov_transient_periods=1)
sweep = bifurcation.sweep(cfg, "excitation_frequency", [1.4], lyapunov=True, settings=settings)
stats = {k.__name__: [sum(k.stats.cache_hits.values()), sum(k.stats.cache_misses.values())]
         for k in (integrate.advance_kernel, sensor._chunk, lyapunov._benettin_batch,
                   integrate.batch_kernel, model._pair_columns)}
print(json.dumps({"stats": stats, "finite": bool(np.isfinite(rows).all()
                                                  and np.isfinite(sweep.lyapunov).all())}))
"""


@pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="needs compilation")
@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="compiles ahead on a second core")
def test_ahead_compiles_the_second_kernel_in_a_child_with_the_real_argument_types(tmp_path):
    """On an empty cache a stepper with the sensor chain, and a sweep with Lyapunov exponents,
    each compile their second kernel in a child process (compiled.ahead) while this process
    compiles the first (the stepper also its per-pair kernel tables, a live fault's, which the
    node then needs without compiling): this process then loads them from the cache (a hit, no
    miss), which holds only if the warmup's argument types are the real call's. A second run
    in the same cache compiles nothing.
    """
    cache = tmp_path / "cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    runs = [json.loads(subprocess.run([sys.executable, "-c", _AHEAD_PROBE], env=env,
                                      capture_output=True, text=True, check=True,
                                      timeout=900).stdout.strip().splitlines()[-1])
            for _ in range(2)]
    cold, warm = runs[0]["stats"], runs[1]["stats"]
    assert runs[0]["finite"] and runs[1]["finite"]
    assert cold["advance_kernel"][1] >= 1 and cold["_benettin_batch"][1] >= 1   # compiled here
    assert cold["_chunk"] == [1, 0] and cold["batch_kernel"] == [1, 0]          # by the child
    assert cold["_pair_columns"] == [1, 0]
    assert all(hits >= 1 and misses == 0 for hits, misses in warm.values()), warm


_DAEMON_PROBE = """
import multiprocessing
from gear_vibration_sim import compiled

class Cold:                        # a dispatcher whose cache index is empty
    class _cache:
        class _cache_file:
            @staticmethod
            def _load_index():
                return {}

def child():
    warmup = compiled.Warmup((Cold,), len, ([],))
    compiled.ahead(warmup, warmup)

if __name__ == "__main__":
    proc = multiprocessing.get_context("fork").Process(target=child, daemon=True)
    proc.start()
    proc.join()
    print(proc.exitcode)
"""


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="compiles ahead on a second core")
def test_ahead_in_a_daemonic_process_leaves_the_compiling_to_the_caller():
    """A dask worker is a daemonic process, which may not start children: compiling ahead
    there raised ("daemonic processes are not allowed to have children"), and every dataset
    run on a cold cache failed; it now returns and the caller's calls compile."""
    out = subprocess.run([sys.executable, "-c", _DAEMON_PROBE], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip().splitlines()[-1] == "0"
