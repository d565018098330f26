# The two set-up commands of the README: `make demo` and `make test`.
# Both build a local .venv (torch 2.13 first) and the system packages MuJoCo needs.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= osmesa
export PYOPENGL_PLATFORM ?= osmesa

.PHONY: install system-deps demo test test-all bench lint clean libero test-libero bench-libero

# libosmesa6 (MuJoCo offscreen rendering): nothing to do when it (or libOSMesa) is installed; installed with
# apt-get when missing and running as root; otherwise stops with the command to run.
system-deps:
	@if ! { dpkg -s libosmesa6 || ldconfig -p | grep -q libOSMesa; } >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing libosmesa6 (MuJoCo offscreen rendering)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libosmesa6 >/dev/null; \
	  else \
	    echo "error: libosmesa6 (MuJoCo offscreen rendering, MUJOCO_GL=osmesa) is not installed." >&2; \
	    echo "run:   sudo apt-get install -y libosmesa6   and then this make command again" >&2; \
	    exit 1; \
	  fi; \
	fi

$(VENV)/.installed: pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch first, pinned to 2.13.0, so that no other dependency picks the build; a torch 2.13 already in
	# the venv (a CUDA build, say) satisfies the pin and is kept.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev]"
	@touch $@

install: system-deps $(VENV)/.installed

demo: install
	$(PY) -m dlam.recipes.demo

# `make test` (and CI) installs the extras so that every env test runs, not skips.
test: libero
	$(PY) -m pytest -q tests; rc=$$?; if [ $$rc -eq 5 ]; then echo "no tests collected"; exit 0; fi; exit $$rc

test-all: install
	$(PY) -m pytest -q -m "" tests

bench: install
	$(PY) -m dlam.bench pretrain-step

# The extras: libero (robosuite 1.4, LIBERO, its assets; pins numpy<2) with its offline set-up
# (LIBERO's config.yaml in $(VENV)/libero and the asset link), and lerobot (pyarrow).
$(VENV)/.extras-installed: pyproject.toml $(VENV)/.installed
	$(PY) -m pip install -q -e ".[dev,libero,lerobot]"
	$(PY) -m dlam.envs.libero_setup
	@touch $@

libero: install $(VENV)/.extras-installed

test-libero: libero
	$(PY) -m pytest -q tests/envs/test_libero_env.py tests/envs/test_robosuite_env.py

bench-libero: libero
	$(PY) -m dlam.bench libero-env

lint: install
	$(VENV)/bin/ruff check dlam tests scripts
	$(VENV)/bin/ruff format --check dlam tests scripts

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
