# pegvib_opt — every target that runs code first makes .venv and installs what it
# needs, so each works as the first command on a fresh clone: the study targets the
# package alone (runtime dependencies), test/lint/bench/docs also its dev, distributed
# and docs extras.
# The study targets use the default study files shipped in pegvib_opt/configs/
# (studies/*.toml are copies to read; override one key with
# `pegvib-opt study-... --set section.key=value`).
.DEFAULT_GOAL := help
SHELL := /bin/bash

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
RUN_STAMP := $(VENV)/.runtime-stamp
PYTEST_ARGS ?= -n 2

.PHONY: help venv warmup os-tools test test-all lint docs bench bench-cold study-frequency-ratio study-impact \
        optimise-placement study-engagement study-strategies study-codesign studies report clean

help: ## list the targets
	@grep -E '^[a-zA-Z_-]+:.*?## ' $(MAKEFILE_LIST) | \
	  awk 'BEGIN {FS = ":.*?## "}; {printf "  make %-24s %s\n", $$1, $$2}'

$(RUN_STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
	$(PY) -m pegvib_opt.cli warmup  # compile and cache the numba kernels once, now
	touch $(RUN_STAMP)

$(STAMP): $(RUN_STAMP) pyproject.toml
	$(PY) -m pip install --quiet -e '.[dev,distributed,docs]'
	touch $(STAMP)

venv: $(STAMP) ## create .venv, install the package with its dev, distributed and docs extras, compile its kernels

warmup: $(RUN_STAMP) ## compile and cache every numba kernel (done after install; again after editing a kernel)
	$(PY) -m pegvib_opt.cli warmup

test: $(STAMP) os-tools ## fast test suite (slow tests excluded)
	$(PY) -m pytest $(PYTEST_ARGS) -q

# Chromium (the report's browser test) and poppler-utils (pdffonts, the figure tests):
# installed from the OS packages when missing and running as root; else those tests skip.
os-tools:
	@command -v chromium >/dev/null && command -v pdffonts >/dev/null || \
	  { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    chromium poppler-utils >/dev/null; } || \
	  echo "note: chromium/pdffonts missing (not root or no apt-get): their tests skip"

test-all: $(STAMP) os-tools ## every test, slow ones included
	$(PY) -m pytest $(PYTEST_ARGS) -q -m ''

lint: $(STAMP) ## ruff
	$(PY) -m ruff check pegvib_opt studies tests

docs: $(STAMP) ## the documentation site (mkdocs, warnings are errors) -> site/
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

bench-cold: $(STAMP) ## issue 25's figures only (cold study, CLI, kernels, sampler) as new/old ratios
	$(PY) studies/bench_cold.py

bench: $(STAMP) ## speed benchmarks, printed as ratios measured in one run
	$(PY) studies/bench_vibration.py
	$(PY) studies/bench_impact.py
	$(PY) studies/bench_engagement.py
	$(PY) studies/bench_strategies.py
	$(PY) studies/bench_integrity.py
	$(PY) studies/bench_cold.py

study-frequency-ratio: $(RUN_STAMP) ## chapter 3: k-theta maps, Optuna search, reproduction table -> results/frequency_ratio/
	$(PY) studies/frequency_ratio.py --out results/frequency_ratio

study-impact: $(RUN_STAMP) ## chapter 2: impulse and departure-angle studies, claims table -> results/impact/
	$(PY) studies/impact.py --out results/impact

optimise-placement: $(RUN_STAMP) ## chapter 2: IPOPT configuration/chamfer/placement optimisation -> results/placement/
	$(PY) studies/placement.py --out results/placement

study-engagement: $(RUN_STAMP) ## chapter 4: simulated bench, force-based strategy -> results/engagement/
	$(PY) studies/engagement.py --out results/engagement

study-codesign: $(RUN_STAMP) ## chamfer + vibration + placement co-design: Pareto front, verification, bench, claims -> results/codesign/
	$(PY) studies/codesign.py --config studies/codesign.toml --out results/codesign

study-strategies: $(RUN_STAMP) ## search strategies under robot limits: families x ratios, Optuna, bench -> results/strategies/
	$(PY) studies/strategies.py --config studies/strategies.toml --out results/strategies

studies: study-frequency-ratio study-impact optimise-placement study-engagement study-strategies study-codesign ## every study

report: $(RUN_STAMP) ## one self-contained page of every study found below results/ -> results/report.html
	$(PY) -m pegvib_opt.cli report results

clean: ## remove generated results and caches (keeps .venv)
	find results -mindepth 1 -not -name README.md -exec rm -rf {} +
	rm -rf .pytest_cache .ruff_cache .hypothesis
