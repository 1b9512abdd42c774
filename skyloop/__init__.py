"""skyloop: a MAVLink SITL flight simulator.

This small package holds what every other package shares and nothing else: the
version and the project's exception root.  Physics lives in :mod:`vehicles`, the
flight software in :mod:`autopilot`, the loop and the outside world in :mod:`sitl`,
offline analysis in :mod:`tools`.
"""
from skyloop.errors import SkyloopError
from skyloop.kernel_cache import refresh as _refresh_kernel_cache

_refresh_kernel_cache()

__all__ = ["SkyloopError", "__version__"]


def __getattr__(name: str):
    """``__version__`` from the installed metadata, read on first use: importlib.metadata
    costs ~0.1-0.3 s, most of `skyloop --help` on a busy machine."""
    if name != "__version__":
        raise AttributeError(f"module 'skyloop' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version
    try:
        value = version("skyloop")
    except PackageNotFoundError:  # running from a source tree that is not installed
        value = "0.0.0+unknown"
    globals()["__version__"] = value
    return value
