# freecad-blendspline: set-up, demo and tests on Debian 12 (bookworm).
#
#   make demo    venv + pip install ".[cadquery,demo]", then blend the demo part into out/
#   make test    venv + pip install ".[cadquery,dev]" + Debian's FreeCAD 0.20, then the whole pytest suite
#   make venv    only the virtual environment .venv (Debian's /usr/bin/python3, FreeCAD's Python)
#   make bench   rerun the fast benchmarks and write bench/RESULTS.md (BENCH_RUN=all: also the slow ones)
#   make clean   remove outputs, caches, build files and install stamps (keeps .venv)
#   make distclean   clean, and remove .venv too
#
# Missing Debian packages (python3-venv; freecad-python3, xvfb, xauth for the tests) are installed with
# apt-get when running as root, else the build stops and names them.  Nothing else is downloaded except
# from PyPI by pip.

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help
# apt-get and pip must never run concurrently, whatever -j says
.NOTPARALLEL:

# Debian's Python 3.11: the interpreter FreeCAD 0.20.2 from Debian is built for, so the venv can import it
SYSTEM_PYTHON ?= /usr/bin/python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
PYTEST_ARGS ?= -q -n 2 --dist loadgroup
OUT ?= out
APT_GET ?= apt-get

# Debian packages: for the venv, and for the tests (FreeCAD 0.20 + a headless X server for its GUI)
APT_VENV := python3 python3-venv
APT_TEST := freecad-python3 xvfb xauth

STAMP_VENV := $(VENV)/.stamp-venv
STAMP_DEMO := $(VENV)/.stamp-install-demo
STAMP_TEST := $(VENV)/.stamp-install-test
# the project is re-installed when its metadata or any file of its two packages changes; setuptools'
# build/ is removed first, since a stale build/lib would put deleted modules back into the wheel
PROJECT_FILES := pyproject.toml README.md LICENSE \
	$(shell find kernel freecad_blendspline -type f -not -path '*/__pycache__/*' -not -name '*.pyc' 2>/dev/null)

export PIP_DISABLE_PIP_VERSION_CHECK := 1
export PIP_ROOT_USER_ACTION := ignore
export PIP_NO_INPUT := 1
export DEBIAN_FRONTEND := noninteractive
# small dense solves are much slower with threaded BLAS on a shared 2-core machine (and pytest runs 2 workers)
export OPENBLAS_NUM_THREADS ?= 1

# $(call apt_ensure,PACKAGES): install the PACKAGES that are not installed (apt-get update first, unless
# the package lists are less than an hour old); without root, stop and name the packages to install.
define apt_ensure
@missing=""; \
	for p in $(1); do \
	  dpkg-query -W -f='$${Status}' "$$p" 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" != 0 ]; then \
	    echo "error: missing Debian packages:$$missing" >&2; \
	    echo "error: install them as root, then re-run make:  apt-get install$$missing" >&2; \
	    exit 1; \
	  fi; \
	  echo "make: installing Debian packages:$$missing"; \
	  if [ -z "$$(find /var/lib/apt/lists -maxdepth 1 -name '*_Packages*' -mmin -60 2>/dev/null | head -n1)" ]; then \
	    $(APT_GET) update; \
	  fi; \
	  $(APT_GET) install -y --no-install-recommends $$missing; \
	fi
endef

.PHONY: help venv demo test bench clean distclean

help:
	@sed -n '3,9s/^# \{0,1\}//p' Makefile

venv: $(STAMP_VENV)

# The venv is (re)created only when missing or not built on $(SYSTEM_PYTHON).
$(STAMP_VENV):
	$(call apt_ensure,$(APT_VENV))
	@want="$$($(SYSTEM_PYTHON) -c 'import sys; print(sys.prefix, sys.version_info[:2])')"; \
	have="$$($(PY) -c 'import sys; print(sys.base_prefix, sys.version_info[:2])' 2>/dev/null || true)"; \
	if [ "$$have" != "$$want" ]; then \
	  echo "make: creating $(VENV) with $(SYSTEM_PYTHON) ($$want)"; \
	  $(SYSTEM_PYTHON) -m venv --clear $(VENV); \
	fi
	$(PIP) install --upgrade pip "setuptools>=77"
	@touch $@

$(STAMP_DEMO): $(STAMP_VENV) $(PROJECT_FILES)
	rm -rf build *.egg-info
	$(PIP) install ".[cadquery,demo]"
	rm -rf build *.egg-info
	@touch $@

$(STAMP_TEST): $(STAMP_VENV) $(PROJECT_FILES)
	rm -rf build *.egg-info
	$(PIP) install ".[cadquery,dev]"
	rm -rf build *.egg-info
	@touch $@

demo: $(STAMP_DEMO)
	$(PY) -m freecad_blendspline demo --out $(OUT)

# FREECAD_LIB: the folder of FreeCAD.so (Debian: /usr/lib/freecad-python3/lib); tests/conftest.py puts it
# on sys.path (and finds it by itself when unset) and fails the run if FreeCAD cannot be imported.
test:
	$(call apt_ensure,$(APT_VENV) $(APT_TEST))
	@$(MAKE) --no-print-directory $(STAMP_TEST)
	@if [ -z "$${FREECAD_LIB:-}" ]; then \
	  FREECAD_LIB="$$(dpkg-query -S '/usr/lib/*/FreeCAD.so' 2>/dev/null | sed -n 's|^[^:]*: \(.*\)/FreeCAD\.so$$|\1|p' | head -n1)"; \
	fi; \
	export FREECAD_LIB; echo "make: FREECAD_LIB=$$FREECAD_LIB"; \
	MPLBACKEND=Agg QTWEBENGINE_CHROMIUM_FLAGS=--no-sandbox $(PY) -m pytest $(PYTEST_ARGS)

# benchmarks (not tests): bench/summary.py reruns the fast scripts (blends, blend pairs, corners, solids, ERB
# throughput; a few minutes) and writes bench/RESULTS.md, a summary table with ratios against OCC over all
# bench/RESULTS_*.md; the slow ones (ERBS to NURBS ~12 min, the long fuzz run ~8 min) are read from their
# stored tables unless BENCH_RUN=all (or names: BENCH_RUN="corners erbs_to_nurbs")
BENCH_RUN ?= fast
bench: $(STAMP_TEST)
	$(PY) bench/summary.py --run $(BENCH_RUN)

clean:
	rm -rf $(OUT) build dist *.egg-info .pytest_cache .hypothesis $(STAMP_DEMO) $(STAMP_TEST)
	find . -path ./$(VENV) -prune -o -type d -name __pycache__ -print0 | xargs -0 rm -rf

distclean: clean
	rm -rf $(VENV)
