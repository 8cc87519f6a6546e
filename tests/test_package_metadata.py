"""Packaging metadata: FreeCAD's package.xml, the workbench entry points, pyproject.toml and the wheel.

References are independent of the code under test: xml.etree and FreeCAD's own Metadata parser for
package.xml, the ast of InitGui.py, tomllib for pyproject.toml, and a wheel built by pip/setuptools.
"""

from __future__ import annotations

import ast
import datetime
import importlib
import json
import os
import shutil
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

NS = {"p": "https://wiki.freecad.org/Package_Metadata"}
CLASSNAME = "BlendSplineWorkbench"
VERSION = "0.1.0"


# ----------------------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def pkg(repo_root: Path) -> ET.Element:
    root = ET.parse(repo_root / "package.xml").getroot()
    assert root.tag == "{%s}package" % NS["p"], "package.xml must use the Package_Metadata namespace"
    return root


@pytest.fixture(scope="module")
def workbench(pkg: ET.Element) -> ET.Element:
    wbs = pkg.findall("p:content/p:workbench", NS)
    assert len(wbs) == 1, "package.xml must declare exactly one <content><workbench>"
    return wbs[0]


@pytest.fixture(scope="module")
def pyproject(repo_root: Path) -> dict:
    with open(repo_root / "pyproject.toml", "rb") as f:
        return tomllib.load(f)


@pytest.fixture(scope="module")
def initgui(repo_root: Path) -> ast.Module:
    return ast.parse((repo_root / "InitGui.py").read_text(encoding="utf-8"), "InitGui.py")


def text(el: ET.Element, path: str) -> str:
    found = el.find(path, NS)
    assert found is not None and (found.text or "").strip(), f"package.xml: <{path}> missing or empty"
    return found.text.strip()


# -------------------------------------------------------------------------------------- package.xml


def test_package_xml_required_fields(pkg: ET.Element, repo_root: Path) -> None:
    assert pkg.get("format") == "1"
    assert text(pkg, "p:name") == "BlendSpline"
    assert len(text(pkg, "p:description")) > 40
    assert text(pkg, "p:version") == VERSION
    datetime.date.fromisoformat(text(pkg, "p:date"))  # YYYY-MM-DD

    maintainer = pkg.find("p:maintainer", NS)
    assert maintainer is not None and maintainer.text.strip()
    assert "@" in maintainer.get("email", "")

    lic = pkg.find("p:license", NS)
    assert lic is not None and lic.text.strip() == "LGPL-2.1-or-later"
    license_file = repo_root / lic.get("file", "")
    assert license_file.is_file(), f"<license file=...> must name an existing file: {license_file}"
    license_text = license_file.read_text(encoding="utf-8")
    assert "GNU LESSER GENERAL PUBLIC LICENSE" in license_text
    assert "Version 2.1, February 1999" in license_text

    urls = {u.get("type"): u for u in pkg.findall("p:url", NS)}
    assert "repository" in urls and urls["repository"].get("branch") == "main"
    assert all(u.text.strip().startswith("https://") for u in urls.values())

    icon = repo_root / text(pkg, "p:icon")
    assert icon.is_file()


def test_package_xml_workbench(workbench: ET.Element, repo_root: Path) -> None:
    assert text(workbench, "p:name") == "BlendSpline"
    assert text(workbench, "p:classname") == CLASSNAME
    subdir = text(workbench, "p:subdirectory")
    assert subdir == "./"
    # FreeCAD resolves the workbench icon relative to the subdirectory (FreeCADGuiInit.GeneratePackageIcon)
    icon = repo_root / subdir / text(workbench, "p:icon")
    assert icon.is_file(), f"workbench icon {icon} does not exist"
    assert text(workbench, "p:freecadmin") == "0.20"
    depends = {d.text.strip() for d in workbench.findall("p:depend", NS)}
    assert {"numpy", "scipy"} <= depends
    assert (repo_root / subdir / "InitGui.py").is_file()


def test_package_xml_parsed_by_freecad(repo_root: Path) -> None:
    """FreeCAD 0.20's own parser (it runs on every start-up: a bad package.xml breaks all addons)."""
    probe = r"""
import json, sys
sys.path.append(sys.argv[1])
import FreeCAD
m = FreeCAD.Metadata(sys.argv[2])
wb = m.Content["workbench"][0]
print(json.dumps({"name": m.Name, "version": m.Version, "supported": m.supportsCurrentFreeCAD(),
                  "classname": wb.Classname, "subdirectory": wb.Subdirectory, "icon": wb.Icon,
                  "wb_supported": wb.supportsCurrentFreeCAD(),
                  "depend": [d["package"] for d in wb.Depend]}))
"""
    lib = os.environ["FREECAD_LIB"]  # set by conftest.py, which fails the run when FreeCAD is missing
    r = subprocess.run(
        [sys.executable, "-c", probe, lib, str(repo_root / "package.xml")],
        capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 0, r.stderr
    meta = json.loads(r.stdout.strip().splitlines()[-1])
    assert meta == {
        "name": "BlendSpline", "version": VERSION, "supported": True,
        "classname": CLASSNAME, "subdirectory": "./",
        "icon": "resources/icons/BlendSplineWorkbench.svg", "wb_supported": True,
        "depend": ["numpy", "scipy"],
    }


# -------------------------------------------------------------------------------- InitGui.py / icons


def test_initgui_defines_and_registers_the_workbench(initgui: ast.Module) -> None:
    classes = {n.name: n for n in initgui.body if isinstance(n, ast.ClassDef)}
    assert CLASSNAME in classes, f"InitGui.py must define class {CLASSNAME}"
    cls = classes[CLASSNAME]
    assert [ast.unparse(b) for b in cls.bases] == ["Gui.Workbench"]

    attrs = {
        t.id: n.value
        for n in cls.body if isinstance(n, ast.Assign)
        for t in n.targets if isinstance(t, ast.Name)
    }
    assert ast.literal_eval(attrs["MenuText"]) == "BlendSpline"
    assert ast.literal_eval(attrs["ToolTip"])
    assert "Icon" in attrs

    methods = {n.name: n for n in cls.body if isinstance(n, ast.FunctionDef)}
    assert {"Initialize", "GetClassName"} <= set(methods)
    returns = [n.value for n in ast.walk(methods["GetClassName"]) if isinstance(n, ast.Return)]
    assert [ast.literal_eval(v) for v in returns] == ["Gui::PythonWorkbench"]
    # the GUI package is imported lazily, inside Initialize(), never at the top level of InitGui.py
    lazy = [n for n in ast.walk(methods["Initialize"]) if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert any("freecad_blendspline.gui" in ast.unparse(n) for n in lazy)
    top_imports = [ast.unparse(n) for n in initgui.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert all("freecad_blendspline" not in s and "numpy" not in s for s in top_imports), top_imports

    calls = [ast.unparse(n) for n in initgui.body if isinstance(n, ast.Expr)]
    assert f"Gui.addWorkbench({CLASSNAME}())" in calls


def test_init_py_is_thin(repo_root: Path) -> None:
    tree = ast.parse((repo_root / "Init.py").read_text(encoding="utf-8"), "Init.py")
    imports = [ast.unparse(n) for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    heavy = ("numpy", "scipy", "OCP", "cadquery", "build123d", "kernel", "freecad_blendspline")
    assert not [s for s in imports if any(h in s for h in heavy)], imports


@pytest.mark.parametrize("name", ["BlendSplineWorkbench.svg", "BlendSplineAbout.svg"])
def test_icons_are_real_svg(repo_root: Path, name: str) -> None:
    root = ET.parse(repo_root / "resources" / "icons" / name).getroot()
    svg = "{http://www.w3.org/2000/svg}"
    assert root.tag == svg + "svg"
    assert root.get("viewBox")
    shapes = [e for e in root.iter() if e.tag[len(svg):] in {"path", "circle", "rect", "polyline", "line"}]
    assert len(shapes) >= 3, f"{name} should be a drawing, not a placeholder"


def test_gui_package_is_cheap_to_import(repo_root: Path) -> None:
    """freecad_blendspline.gui names its commands without needing FreeCAD; their icons exist."""
    gui = importlib.import_module("freecad_blendspline.gui")
    assert Path(gui.__file__).resolve().is_relative_to(repo_root)
    assert "BlendSpline_About" in gui.MENU_COMMANDS
    assert Path(gui.icon("BlendSplineAbout.svg")).is_file()
    for mod in gui.COMMAND_MODULES:
        assert (repo_root / "freecad_blendspline" / "gui" / f"{mod}.py").is_file()


# ----------------------------------------------------------------------------------- pyproject.toml


def test_pyproject_declares_the_distribution(pyproject: dict, repo_root: Path) -> None:
    project = pyproject["project"]
    assert project["name"] == "freecad-blendspline"
    assert project["version"] == VERSION
    assert project["requires-python"] == ">=3.11"
    assert set(project["dependencies"]) == {"numpy>=1.24", "scipy>=1.10", "tqdm>=4.66"}
    extras = project["optional-dependencies"]
    # one OCCT family (see the comment in pyproject.toml); the lower bounds asked for are kept
    assert set(extras["cadquery"]) == {"cadquery-ocp>=7.9.3.1,<8", "cadquery>=2.5", "build123d>=0.9"}
    assert {"pytest>=7.4", "hypothesis>=6.80", "matplotlib>=3.7", "mpmath>=1.3",
            "pytest-xdist>=3.3"} <= set(extras["dev"])
    assert project["scripts"] == {"blendspline": "freecad_blendspline.cli:main"}
    assert pyproject["tool"]["pytest"]["ini_options"]["testpaths"] == ["tests"]
    assert (repo_root / project["readme"]).is_file()


def declared_packages(pyproject: dict, repo_root: Path) -> list[str]:
    from setuptools import find_packages

    find = pyproject["tool"]["setuptools"]["packages"]["find"]
    return sorted(find_packages(where=str(repo_root / find["where"][0]), include=find["include"]))


def test_declared_packages_import_from_the_checkout(pyproject: dict, repo_root: Path) -> None:
    packages = declared_packages(pyproject, repo_root)
    assert {"kernel", "freecad_blendspline", "freecad_blendspline.gui"} <= set(packages), packages
    for name in packages:
        mod = importlib.import_module(name)
        # the checkout is tested, not a pip-installed copy (pytest's pythonpath = ["."])
        assert Path(mod.__file__).resolve().is_relative_to(repo_root), (name, mod.__file__)


def test_wheel_contents(pyproject: dict, repo_root: Path, tmp_path: Path) -> None:
    """Build the wheel (offline, from a copy of the sources) and check what `pip install .` installs."""
    src = tmp_path / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(repo_root / name, src / name)
    for name in ("kernel", "freecad_blendspline"):
        shutil.copytree(repo_root / name, src / name, ignore=ignore)
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(tmp_path / "dist"), str(src)],
        capture_output=True, text=True, timeout=300,
        env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"},
    )
    assert r.returncode == 0, (
        f"pip wheel failed (needs setuptools>=77 in this environment, see the dev extra):\n"
        f"{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    )
    (wheel,) = (tmp_path / "dist").glob("freecad_blendspline-0.1.0-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        dist_info = "freecad_blendspline-0.1.0.dist-info/"
        metadata = z.read(dist_info + "METADATA").decode()
        entry_points = z.read(dist_info + "entry_points.txt").decode()

    for pkg in declared_packages(pyproject, repo_root):
        init = pkg.replace(".", "/") + "/__init__.py"
        assert init in names, f"{init} missing from the wheel"
    data = {  # package data, e.g. tables under kernel/data (none is fine)
        p.relative_to(repo_root).as_posix()
        for p in (repo_root / "kernel" / "data").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    assert data <= names, f"package data missing from the wheel: {sorted(data - names)}"
    tops = {n.split("/", 1)[0] for n in names}
    assert tops == {"kernel", "freecad_blendspline", dist_info.rstrip("/")}, tops

    assert "Name: freecad-blendspline" in metadata
    assert f"Version: {VERSION}" in metadata
    assert "Requires-Python: >=3.11" in metadata
    for req in ("numpy>=1.24", "scipy>=1.10"):
        assert f"Requires-Dist: {req}\n" in metadata
    assert "blendspline = freecad_blendspline.cli:main" in entry_points
