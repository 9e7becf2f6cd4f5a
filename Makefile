# synchrosim: `make demo` runs the main job, `make test` runs the tests.
# Both create (or reuse) a virtual environment in .venv with pinned dependencies.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.synchrosim-installed
OUT    ?= out

.PHONY: demo test bench venv clean

venv: $(STAMP)

$(STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	tools/pip-install $(PY) --quiet --disable-pip-version-check -r requirements.lock
	tools/pip-install $(PY) --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	@touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/synchrosim reproduce --out $(OUT)/report
	@echo "demo: open $(OUT)/report/index.html"

test: $(STAMP)
	$(PY) -m pytest -q -n 2

bench: $(STAMP)
	$(PY) benchmarks/accuracy_report.py
	$(PY) benchmarks/bench_batch.py
	$(PY) benchmarks/bench_constant.py
	$(PY) benchmarks/bench_profiles.py
	$(PY) benchmarks/bench_event.py
	$(PY) benchmarks/bench_generic.py
	$(PY) benchmarks/bench_startup.py
	$(PY) benchmarks/bench_sweep.py
	$(PY) benchmarks/bench_rig.py
	$(PY) benchmarks/bench_app.py
	$(PY) benchmarks/bench_optimize.py

clean:
	rm -rf $(VENV) $(OUT) build src/*.egg-info
