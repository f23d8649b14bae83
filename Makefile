# Two commands set everything up on a fresh machine with python3 and make:
#   make demo   -- virtual environment, volkit installed, default lecture demo rendered into out/
#   make test   -- the same environment plus test extras, whole test suite
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out
JOBS ?= 2

.PHONY: demo test install install-test lessons site exercises bench bench-gpu bench-batch bench-path bench-plan bench-mitsuba stability clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e '.[lessons]'
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e '.[test]'
	touch $@ $(VENV)/.installed

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test

demo: $(VENV)/.installed
	$(BIN)/volkit demo --out $(OUT)

test: $(VENV)/.installed-test
	$(BIN)/python -m pytest -n $(JOBS) --dist load --maxschedchunk 1 -q tests

lessons: $(VENV)/.installed
	$(BIN)/volkit lesson all --quick --out $(OUT)

# The course site (every lesson executed, with its figures): out/site/index.html. SITE_FLAGS=--full for the
# lecture's sizes; CI builds it in quick mode and fails on a lesson error, a broken link or a missing image.
site: $(VENV)/.installed
	$(BIN)/volkit site --out $(OUT)/site -j $(JOBS) $(SITE_FLAGS)

exercises: $(VENV)/.installed
	$(BIN)/volkit exercises --check

bench: $(VENV)/.installed-test
	$(BIN)/python -m volkit.bench --out $(OUT)/bench

bench-gpu: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_gpu.py --out $(OUT)/bench

bench-batch: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_batch.py --count 200 --jobs $(JOBS) --out $(OUT)/bench/batch

bench-path: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_path.py --out $(OUT)/bench

bench-plan: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_plan.py --out $(OUT)/bench

bench-mitsuba: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_mitsuba.py --out $(OUT)/bench $(MITSUBA_FLAGS)

stability: $(VENV)/.installed
	$(BIN)/volkit stability --out $(OUT)/stability

clean:
	rm -rf $(VENV) $(OUT) *.egg-info
