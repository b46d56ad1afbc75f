"""gear_vibration_sim: a gear-bearing vibration model with fractal mesh stiffness and friction.

The physics core (``surface``, ``geometry``, ``stiffness``, ``friction``, ``model``,
``integrate``, ``analysis``) imports no ROS; ``gear_vibration_sim.ros`` is the ROS 2 adapter.
"""



def __getattr__(name: str) -> str:
    """``__version__``: the installed version (written once, in package.xml; setup.py reads it
    from there), ``"unknown"`` from a source tree that was never installed. Read on first use:
    importlib.metadata takes ~40 ms to import, which every process that imports the package
    paid, the dataset workers' fork server before its preload ignores SIGINT (the longer a
    Ctrl-C there gives a traceback).
    """
    if name != "__version__":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version(__name__)
    except PackageNotFoundError:
        found = "unknown"
    globals()["__version__"] = found
    return found
