"""Shared test set-up.  Keep it small: only what several test modules need, each piece documented.

1. The checkout is what is tested: pyproject.toml sets pytest's `pythonpath = ["."]`, so `kernel` and
   `freecad_blendspline` are imported from the repository root even where a copy is pip-installed.
2. FreeCAD 0.20 (Debian's `freecad-python3`) must be importable from the venv's Python.  This file finds
   its lib folder (the one holding FreeCAD.so: $FREECAD_LIB, else Debian's /usr/lib/freecad-python3/lib,
   else whatever dpkg knows), appends it to sys.path and exports FREECAD_LIB for subprocesses.  If FreeCAD
   cannot be found or imported, the whole run stops with an error: FreeCAD tests are never skipped.
   It does not import FreeCAD into the test process itself; tests that need it do `import FreeCAD`.
3. Fixture `repo_root`: the repository root (a pathlib.Path).
4. One-line summaries recorded by tests (user property "summary", e.g. the fuzz run) are printed at the end.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
_FREECAD_VERSION = pytest.StashKey[str]()

# Where Debian's FreeCAD 0.20 keeps FreeCAD.so (package libfreecad-python3-0.20), then other known places.
FREECAD_LIB_CANDIDATES = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib")

FREECAD_INSTALL_HINT = (
    "install Debian's FreeCAD 0.20 for Python 3 (as root: apt-get install freecad-python3 xvfb xauth; "
    "`make test` does this), or set FREECAD_LIB to the folder that holds FreeCAD.so"
)


def find_freecad_lib() -> tuple[str | None, str]:
    """Return (folder holding FreeCAD.so or None, how it was looked for)."""
    env = os.environ.get("FREECAD_LIB")
    if env:
        ok = os.path.isfile(os.path.join(env, "FreeCAD.so"))
        return (env if ok else None), f"FREECAD_LIB={env!r}" + ("" if ok else " has no FreeCAD.so")
    for d in FREECAD_LIB_CANDIDATES:
        if os.path.isfile(os.path.join(d, "FreeCAD.so")):
            return d, f"found {d}/FreeCAD.so"
    try:  # any other Debian package layout
        out = subprocess.run(
            ["dpkg-query", "-S", "*/FreeCAD.so"], capture_output=True, text=True, timeout=30
        ).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    for line in out.splitlines():
        path = line.split(": ", 1)[-1].strip()
        if path.endswith("/FreeCAD.so") and os.path.isfile(path):
            return os.path.dirname(path), f"dpkg: {line.strip()}"
    return None, f"no FreeCAD.so in {', '.join(FREECAD_LIB_CANDIDATES)} nor known to dpkg"


_FREECAD_LIB, _FREECAD_HOW = find_freecad_lib()
if _FREECAD_LIB is not None:
    os.environ["FREECAD_LIB"] = _FREECAD_LIB
    if _FREECAD_LIB not in sys.path:
        sys.path.append(_FREECAD_LIB)  # appended: FreeCAD's generic module names never shadow others


def pytest_configure(config: pytest.Config) -> None:
    """Stop the run (never skip) when FreeCAD cannot be imported; checked once, in a subprocess."""
    if hasattr(config, "workerinput"):  # an xdist worker: the controller has checked already
        return
    if _FREECAD_LIB is None:
        raise pytest.UsageError(f"FreeCAD not found ({_FREECAD_HOW}): {FREECAD_INSTALL_HINT}")
    probe = (
        "import sys; sys.path.append(sys.argv[1]); import FreeCAD, Part; "
        "print('.'.join(FreeCAD.Version()[:3]))"
    )
    try:
        r = subprocess.run(
            [sys.executable, "-c", probe, _FREECAD_LIB], capture_output=True, text=True, timeout=120
        )
        failed = r.returncode != 0
        detail = (r.stderr or r.stdout).strip()[-2000:]
    except subprocess.TimeoutExpired:
        failed, detail = True, "timed out after 120 s"
    if failed:
        raise pytest.UsageError(
            f"`import FreeCAD, Part` fails in {sys.executable} with {_FREECAD_LIB} on sys.path:\n"
            f"{detail}\n{FREECAD_INSTALL_HINT}"
        )
    config.stash[_FREECAD_VERSION] = f"FreeCAD {r.stdout.strip()} from {_FREECAD_LIB}"


def pytest_report_header(config: pytest.Config) -> str | None:
    return config.stash.get(_FREECAD_VERSION, None)


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (the checkout under test, also the FreeCAD Mod folder)."""
    return REPO_ROOT


def pytest_terminal_summary(terminalreporter) -> None:
    """Print the one-line summaries tests record as the user property "summary" (the fuzz run's tally),
    also from xdist workers (their reports carry user_properties to the controller)."""
    for key in ("passed", "failed"):
        for rep in terminalreporter.stats.get(key, []):
            for name, value in getattr(rep, "user_properties", []):
                if name == "summary":
                    terminalreporter.write_line(str(value))
