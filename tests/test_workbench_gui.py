"""The BlendSpline workbench in FreeCAD 0.20's real GUI, started under Xvfb.

The checkout is installed as a user Mod folder of a throw-away FreeCAD user (temporary HOME; the Mod
folder is a symlink to the repository root), FreeCAD is started with a probe script, and the probe writes
what it saw to a JSON file and exits.  Asserted: the workbench is listed, activates as a Python workbench,
its command and menu exist, the About command runs, and no Python traceback or error is reported.

Notes on FreeCAD 0.20.2 from Debian (found by experiment):
- the user Mod folder is FreeCAD.getUserAppDataDir() + "Mod" = ~/.local/share/FreeCAD/Mod (XDG);
  ~/.FreeCAD/Mod is not read.  The test asks freecadcmd rather than assuming either.
- options must come AFTER the script: with Python 3.11 a leading option (`freecad -l x.py`) is parsed as a
  Python option and FreeCAD crashes (SIGSEGV in Py_EncodeLocale).
- a .py file on the command line is imported as a module once the event loop runs.
- as root, QtWebEngine needs QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox.
- a workbench whose Initialize() raises makes FreeCAD show a modal "Workbench failure" box: the probe
  records and closes every modal dialog, so failures are reported instead of hanging.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

# one FreeCAD start serves every test here: keep them on one xdist worker (`make test` uses --dist loadgroup)
pytestmark = pytest.mark.xdist_group("freecad_gui")

TIMEOUT_S = 120
CLASSNAME = "BlendSplineWorkbench"

APT_HINT = (
    "install the Debian packages freecad-python3 xvfb xauth "
    "(as root: apt-get install freecad-python3 xvfb xauth; `make test` does this)"
)

PROBE = r'''
"""Runs inside FreeCAD's GUI: look at the BlendSpline workbench, write JSON, exit."""
import json, os, sys, traceback

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

OUT = os.environ["BLENDSPLINE_PROBE_OUT"]
SHOT = os.environ.get("BLENDSPLINE_PROBE_SHOT")
R = {"stage": "started", "error": None, "dialogs": []}


def save():
    with open(OUT + ".tmp", "w") as f:
        json.dump(R, f, indent=1)
    os.replace(OUT + ".tmp", OUT)


def stage(name):
    R["stage"] = name
    save()


def close_modal_dialogs():
    """Record and close any modal dialog (e.g. FreeCAD's 'Workbench failure' box)."""
    w = QtGui.QApplication.activeModalWidget()
    if w is None:
        return
    info = {"stage": R["stage"], "title": w.windowTitle(), "class": type(w).__name__}
    if isinstance(w, QtGui.QMessageBox):
        info["text"] = w.text()
        info["detail"] = w.detailedText()
    R["dialogs"].append(info)
    save()
    w.done(0)


def watchdog():
    R["error"] = "probe watchdog: no result after 90 s in stage " + R["stage"]
    save()
    os._exit(3)


def finish(code):
    save()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run():
    try:
        stage("list")
        wbs = FreeCADGui.listWorkbenches()
        R["workbenches"] = sorted(wbs)
        wb = wbs.get("BlendSplineWorkbench")
        if wb is not None:
            R["menu_text"] = wb.MenuText
            R["tooltip"] = wb.ToolTip
            R["icon"] = wb.Icon
        R["active_before"] = FreeCADGui.activeWorkbench().name()

        stage("activate")
        R["activate_returned"] = FreeCADGui.activateWorkbench("BlendSplineWorkbench")
        active = FreeCADGui.activeWorkbench()
        R["active_name"] = active.name()
        R["active_class"] = type(active).__name__
        R["active_cpp_class"] = active.GetClassName()

        stage("commands")
        R["about_registered"] = "BlendSpline_About" in FreeCADGui.listCommands()
        import freecad_blendspline.gui as gui
        R["gui_package"] = os.path.realpath(gui.__file__)
        R["about_pixmap"] = FreeCADGui.Command.get("BlendSpline_About").getInfo().get("pixmap")
        R["workbench_menus"] = active.listMenus()
        R["workbench_toolbars"] = active.listToolbars()
        mw = FreeCADGui.getMainWindow()
        R["menus"] = sorted(a.text().replace("&", "") for a in mw.menuBar().actions())
        R["blendspline_menu"] = None
        for menu in mw.menuBar().findChildren(QtGui.QMenu):
            if menu.title().replace("&", "") == "BlendSpline":
                R["blendspline_menu"] = [a.text().replace("&", "") for a in menu.actions()]

        stage("run_about")  # shows a modal QMessageBox, which close_modal_dialogs records and closes
        FreeCADGui.runCommand("BlendSpline_About")

        stage("screenshot")
        if SHOT:
            QtGui.QApplication.processEvents()
            R["screenshot"] = bool(mw.grab().save(SHOT))
        stage("done")
    except Exception:
        R["error"] = traceback.format_exc()
    finish(0)


_timers = []
for _ms, _fn, _repeat in ((100, close_modal_dialogs, True), (90000, watchdog, False)):
    _t = QtCore.QTimer()
    _t.setSingleShot(not _repeat)
    _t.timeout.connect(_fn)
    _t.start(_ms)
    _timers.append(_t)
save()
QtCore.QTimer.singleShot(200, run)
'''


def tool(env_var: str, names: tuple[str, ...]) -> str:
    """The path of a program: $env_var, else the first of names on PATH or as an absolute path."""
    if os.environ.get(env_var):
        path = shutil.which(os.environ[env_var])
        if not path:
            pytest.fail(f"{env_var}={os.environ[env_var]!r} is not an executable: {APT_HINT}", pytrace=False)
        return path
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    pytest.fail(f"none of {names} found: {APT_HINT}", pytrace=False)


def freecad_env(home: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "XDG_", "QT_"))}
    runtime = home / "run"
    runtime.mkdir(mode=0o700, parents=True, exist_ok=True)
    env.update(
        HOME=str(home),
        XDG_DATA_HOME=str(home / ".local" / "share"),
        XDG_CONFIG_HOME=str(home / ".config"),
        XDG_CACHE_HOME=str(home / ".cache"),
        XDG_RUNTIME_DIR=str(runtime),
        QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox",
        LANG="C.UTF-8",
    )
    env.pop("DISPLAY", None)
    return env


def run_group(
    cmd: list[str], env: dict[str, str], cwd: Path, timeout: float
) -> tuple[int | None, str, str]:
    """Run cmd in its own process group; on timeout kill the whole group (Xvfb, FreeCAD).

    Returns (exit code, or None on timeout; stdout; stderr)."""
    p = subprocess.Popen(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         stdin=subprocess.DEVNULL, text=True, errors="replace", start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
        return p.returncode, out, err
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        return None, out, err


def user_mod_dir(freecadcmd: str, env: dict[str, str], cwd: Path) -> Path:
    """Ask FreeCAD where this user's Mod folder is (0.20 from Debian: ~/.local/share/FreeCAD/Mod)."""
    rc, out, err = run_group(
        [freecadcmd, "-c", "import FreeCAD; print('USERAPPDATA=' + FreeCAD.getUserAppDataDir())"],
        env, cwd, 60,
    )
    lines = [line for line in out.splitlines() if line.startswith("USERAPPDATA=")]
    assert rc == 0 and lines, f"freecadcmd failed (rc={rc}):\n{out[-2000:]}\n{err[-2000:]}"
    return Path(lines[-1].split("=", 1)[1]) / "Mod"


@pytest.fixture(scope="module")
def gui_run(repo_root: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    xvfb_run = tool("XVFB_RUN", ("xvfb-run",))
    freecad = tool("FREECAD_GUI", ("freecad", "/usr/lib/freecad/bin/freecad-python3"))
    freecadcmd = tool("FREECAD_CMD", ("freecadcmd", "/usr/lib/freecad/bin/freecadcmd-python3"))
    if not shutil.which("xauth"):
        pytest.fail(f"xauth not found (xvfb-run needs it): {APT_HINT}", pytrace=False)

    work = tmp_path_factory.mktemp("freecad_gui")
    env = freecad_env(work / "home")
    mod_dir = user_mod_dir(freecadcmd, env, work)
    mod_dir.mkdir(parents=True, exist_ok=True)
    link = mod_dir / "freecad-blendspline"
    link.symlink_to(repo_root, target_is_directory=True)

    script = work / "blendspline_gui_probe.py"  # imported by FreeCAD as a module: a valid module name
    script.write_text(PROBE, encoding="utf-8")
    result_file, log_file, shot = work / "result.json", work / "freecad.log", work / "screenshot.png"
    env.update(BLENDSPLINE_PROBE_OUT=str(result_file), BLENDSPLINE_PROBE_SHOT=str(shot))

    cmd = [xvfb_run, "-a", "-s", "-screen 0 1280x1024x24",
           freecad, str(script), "--log-file", str(log_file)]  # options after the script, see above
    rc, out, err = run_group(cmd, env, work, TIMEOUT_S)
    log = log_file.read_text(errors="replace") if log_file.exists() else ""
    result = json.loads(result_file.read_text()) if result_file.exists() else None
    context = (
        f"\ncommand: {' '.join(cmd)}\nexit code: {rc if rc is not None else f'timeout {TIMEOUT_S} s'}"
        f"\nresult: {json.dumps(result, indent=1)}\nscreenshot: {shot}"
        f"\n--- stdout (tail)\n{out[-3000:]}\n--- stderr (tail)\n{err[-3000:]}\n--- log (tail)\n{log[-4000:]}"
    )
    return {"rc": rc, "result": result, "stdout": out, "stderr": err, "log": log, "context": context,
            "mod_link": link}


def test_freecad_ran_the_probe(gui_run: dict) -> None:
    r = gui_run["result"]
    assert gui_run["rc"] == 0 and r is not None, gui_run["context"]
    assert r["error"] is None and r["stage"] == "done", gui_run["context"]


def test_workbench_is_listed(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert CLASSNAME in r.get("workbenches", []), gui_run["context"]
    assert r["menu_text"] == "BlendSpline"
    assert r["tooltip"]
    icon = Path(r["icon"])
    assert icon.name == "BlendSplineWorkbench.svg" and icon.is_file(), r["icon"]
    assert icon.resolve().is_relative_to(repo_root), "the icon must come from this checkout"
    # our InitGui.py was run from the Mod folder that links to this checkout
    assert f"Initializing {gui_run['mod_link']}" in gui_run["log"], gui_run["context"]


def test_workbench_activates(gui_run: dict, repo_root: Path) -> None:
    r = gui_run["result"] or {}
    assert r.get("activate_returned") is True, gui_run["context"]
    assert r["active_name"] == CLASSNAME
    assert r["active_class"] == CLASSNAME
    assert r["active_cpp_class"] == "Gui::PythonWorkbench"
    assert Path(r["gui_package"]).is_relative_to(repo_root), r["gui_package"]


def test_about_command_and_menu(gui_run: dict) -> None:
    r = gui_run["result"] or {}
    assert r.get("about_registered") is True, gui_run["context"]
    assert Path(r["about_pixmap"]).name == "BlendSplineAbout.svg" and Path(r["about_pixmap"]).is_file()
    assert "BlendSpline" in r["menus"], r["menus"]
    assert "BlendSpline" in r["workbench_menus"], r["workbench_menus"]
    assert r["blendspline_menu"] == ["About BlendSpline"]
    # exactly one modal dialog: the About box, opened by the command; none from a failure anywhere else
    dialogs = r["dialogs"]
    assert [(d["stage"], d["title"]) for d in dialogs] == [("run_about", "About BlendSpline")], dialogs
    assert "BlendSpline 0.1.0" in dialogs[0]["text"]


def test_no_python_errors_reported(gui_run: dict) -> None:
    """No traceback anywhere, no error in FreeCAD's report, no warning that names BlendSpline."""
    streams = {"stdout": gui_run["stdout"], "stderr": gui_run["stderr"], "log": gui_run["log"]}
    tracebacks = [name for name, s in streams.items() if "Traceback (most recent call last)" in s]
    assert not tracebacks, f"Python traceback in {tracebacks}" + gui_run["context"]
    log_lines = gui_run["log"].splitlines()
    errors = [line for line in log_lines if line.startswith("Err:")]
    assert not errors, "\n".join(errors) + gui_run["context"]
    warnings = [line for line in log_lines if line.startswith("Wrn:") and "blendspline" in line.lower()]
    assert not warnings, "\n".join(warnings)
