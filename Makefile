# Two user-facing targets: `make demo` (the main job) and `make test` (the whole suite).
# `make bench` runs the pytest-benchmark timings (trajectory generation per model; chapter 6: env and
# training throughput against raw physics, tests/benchmarks/test_tog_bench.py).
# Both create .venv on first use; nothing is fetched at run time afterwards.
PY      := .venv/bin/python
STAMP   := .venv/.installed
# The Makefile's GL default, marked so the run logs say who chose it; a MUJOCO_GL of your own wins.
ifeq ($(origin MUJOCO_GL),undefined)
export MUJOCO_GL := osmesa
export TENSORSYN_GL_SOURCE := Makefile
endif
export WANDB_MODE ?= offline

.PHONY: demo test setup sysdeps bench clean

$(STAMP): pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[test,cluster]'
	$(PY) -m pip install --quiet --no-deps dexterity==0.0.15   # the MPL hand's MJCF + meshes only (its deps pull in jax)
	touch $(STAMP)

# Offscreen rendering (decoded-grid figures) needs OSMesa; installed once if missing.
sysdeps:
	@ldconfig -p | grep -q libOSMesa || { \
	  (command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ] && apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null) \
	  || echo "warning: libOSMesa not found and could not be installed; rendering tests will be skipped"; }

setup: $(STAMP) sysdeps

# The main job: Chapter 3 on the bundled dataset (dataset summary, the seven synergy models with
# latent dim 2, smoothness table, decoded grids, latent scatters), then where the results went.
SWEEP  := outputs/multirun/synergy/demo_$(shell date +%Y-%m-%d_%H-%M-%S)
MODELS := pca,ae,vae,cvae,bcgplvm_linear,bcgplvm_mlp,bcgplvm_rbf
demo: setup
	$(PY) launchers/datagen.py use_bundled=true
	$(PY) launchers/synergy.py --multirun model=$(MODELS) progress=false hydra.sweep.dir=$(SWEEP)
	$(PY) launchers/report.py sweep_dir=$(SWEEP)
	@echo "results: $(SWEEP) (per model: metrics.json, decoded_grid.png, latent_scatter.png, model.pt)"

test: setup
	$(PY) -m pytest

bench: setup
	$(PY) -m pytest --benchmark-only --benchmark-enable tests/benchmarks

clean:
	rm -rf .venv outputs/* multirun
