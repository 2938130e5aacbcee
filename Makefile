# One-command entry points; each creates .venv on first use.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: eval demo test lint bench clean docs docs-results docs-serve

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# torch first and pinned to the CPU wheel (a plain install pulls a CUDA build of several GB).
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[dev,sb3,marl,benchmarl,zoo,docs]"
	$(PY) -m pip install -q --no-deps rl_zoo3==2.9.2
	# BenchMARL without its declared deps (torchvision, av): the rest are in the benchmarl extra.
	$(PY) -m pip install -q --no-deps benchmarl==1.5.2
	# Ray for the --backend ray of relay-eval and relay-sweep (their tests skip without it).
	$(PY) -m pip install -q -e ".[ray]"
	touch $(STAMP)

eval: $(STAMP)
	$(VENV)/bin/relay-eval
	# a shipped model next to the baseline on the same 1,000 states (see models/models.csv)
	$(VENV)/bin/relay-eval --policy models/ppo_pl_iso_K3.zip --agents 3 --scenario iso \
		--n-states 1000 --out eval/out/model_ppo_pl_iso_K3

demo: $(STAMP)
	$(PY) -m relay_gym.demo --out demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(MAKE) docs
	$(PY) -m pytest

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check relay_gym tests benchmarks

bench: $(STAMP)
	$(PY) benchmarks/bench_env.py

# The documentation site (site/), warnings as errors; docs-results remakes its tables from the
# result files under docs/data/ (fast: no evaluation is run).
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict -q

docs-results: $(STAMP)
	$(PY) docs/scripts/results.py render

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs serve

clean:
	rm -rf $(VENV) demo .pytest_cache site
