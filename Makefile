# autoland-sbo: every target creates .venv and installs the project on first use.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow bench bench-comparison bench-study lint format clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e '.[dev,baselines]'
	touch $(STAMP)

# The paper's budget: 400 Sobol points + up to 30 surrogate iterations, 2 worker processes.
# A second `make demo` resumes (or just re-reports) the run in runs/demo/store.sqlite.
DEMO_OUT := runs/demo
demo: $(STAMP)
	$(BIN)/python -m sbo.optimize --workers 2 --out $(DEMO_OUT) $$(test -f $(DEMO_OUT)/store.sqlite && echo --resume)
	@echo "report: $(DEMO_OUT)/report.md"

# the default suite on 2 processes (a test file stays in one process: its module fixtures are
# built once); pytest alone runs it serially
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadfile

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_alip.py
	$(BIN)/python benchmarks/bench_twin.py
	$(BIN)/python benchmarks/bench_sbo.py
	$(BIN)/python benchmarks/bench_store.py
	$(BIN)/python benchmarks/bench_memory.py
	$(BIN)/python benchmarks/bench_montecarlo.py

# Every method of the product on the landing problem, both protocols (paper: 400-point design +
# 30 queries; scratch: 28 + 100), the 10 evaluation seeds 5-14, as jobs two at a time:
# docs/benchmarks.md "Landing problem on today's twin". Many hours on 2 cores (HEBO only if
# installed). Runs only the jobs not yet published in docs/results/comparison-parts (a killed
# run resumes from runs/study/study.sqlite) and regenerates docs/results/comparison-landing.json.
bench-comparison: $(STAMP)
	$(BIN)/python benchmarks/study_comparison.py --problems landing --protocols scratch,paper --seed-list 5-14 --jobs 2 --json docs/results/comparison-landing.json

# The first sample-efficiency study (4 methods, 10 seeds, about 17 minutes on 2 cores; its figures
# in docs/benchmarks.md are stale for today's twin and box, kept as a record).
bench-study: $(STAMP)
	$(BIN)/python benchmarks/bench_sample_efficiency.py --seeds 10 --initial 400 --iterations 30 --out runs/sample_efficiency/landing-10

# The paper's analyses on our twin (sbo/landing/studies): docs/figures/studies/* and the studies section
# of docs/RESULTS.md; simulations kept in runs/studies/store.sqlite (resumes). About 10 minutes on
# the shared 2-core machine (9 min 52 s from a clean clone of 8bd6084: 6,144 design/test flights).
.PHONY: studies
studies: $(STAMP)
	$(BIN)/python scripts/studies.py --workers 2

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) runs .pytest_cache
