"""The example files installed with rpr3: robot files, run files and design-study specs.

They are the repository's ``examples/`` folder (``robots/``, ``runs/``, ``design/``), shipped
inside the package, so that they can be named from any folder, in a checkout built by
``make develop`` and in an installed wheel alike::

    import rpr3
    import rpr3.examples

    robot = rpr3.Robot.from_file(rpr3.examples.path("robots/asymmetric.toml"))
    run = rpr3.load_run(rpr3.examples.path("runs/clik-test3.toml"))
"""

from __future__ import annotations

import pathlib

__all__ = ["names", "path", "root"]

# In the source tree a link to the repository's examples/; in a wheel, the files themselves.
_ROOT = pathlib.Path(__file__).resolve().parent / "_examples"


def root() -> pathlib.Path:
    """The folder that holds the examples (``robots/``, ``runs/``, ``design/``).

    Raises FileNotFoundError if this installation of rpr3 has no examples (a package built
    without them).
    """
    if not _ROOT.is_dir():
        raise FileNotFoundError(f"this installation of rpr3 has no examples (no folder {_ROOT})")
    return _ROOT


def names() -> list[str]:
    """The name of every example, relative to :func:`root`, sorted (``"robots/reference.toml"``,
    ``"runs/clik-test3.toml"``, ``"design/sweep.toml"``, …).

    Raises FileNotFoundError as :func:`root` does.
    """
    base = root()
    return sorted(p.relative_to(base).as_posix() for p in base.rglob("*.toml") if p.is_file())


def path(name: str) -> pathlib.Path:
    """The path of the example ``name``, one of :func:`names` (e.g. ``"robots/asymmetric.toml"``).

    A run file's relative robot path (``robot = "../robots/asymmetric.toml"``) resolves next to
    it, so ``rpr3.load_run(path("runs/asymmetric-waypoints.toml"))`` works as it does in the
    repository. Raises ValueError for a name that is not an example (the message lists them),
    FileNotFoundError as :func:`root` does.
    """
    known = names()
    if name not in known:
        raise ValueError(f"name: no example {name!r}; the examples are {', '.join(known)}")
    return root() / name
