# impactsim: the Makefile creates the virtual environment on first use and installs everything.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cksum < pyproject.toml | cut -d' ' -f1)
# SPEED and JOINT override configs/system.yaml only when given
SPEED  ?=
JOINT  ?=
JOBS   ?= 2

.PHONY: venv fmus test lint bench bench-diagnosis bench-scatter bench-at-truth bench-tolerance clean simulate validate diagnose

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip==24.3.1
	$(BIN)/python -m pip install -q -e '.[dev]'
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(STAMP)

fmus: $(STAMP)
	$(BIN)/impactsim fmus --jobs $(JOBS)

test: fmus
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -q -n $(JOBS) tests

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

bench: fmus
	$(BIN)/python benchmarks/run.py

# the diagnosis benchmarks, every effect + control through the whole pipeline (hours): the
# project's own cases (set 1, its base model's laws), then the foreign-base report set (other
# laws, generator.STRUCTURES; seed 7000); each writes its confusion table. The foreign tuning
# set is seed 6000 (benchmarks/README.md), never the one reported
bench-diagnosis: fmus
	$(BIN)/python benchmarks/bench_diagnosis.py
	$(BIN)/python benchmarks/bench_diagnosis.py --structure foreign --seed 7000 \
		--work results/bench_foreign7000 --out benchmarks/results/diagnosis_foreign7000.json

# a bench-diagnosis work folder's cases again, each true effect pinned at its true parameters:
# a search miss or the significance rule's power (WORK=results/bench_diagnosis TRUTHS=a,b;
# SCALES=1,1.0001 also pins at the truth times each factor)
WORK ?= results/bench_diagnosis
bench-at-truth: fmus
	$(BIN)/python benchmarks/bench_at_truth.py --work $(WORK) $(if $(TRUTHS),--truths $(TRUTHS)) \
		$(if $(SCALES),--scales $(SCALES)) --out $(WORK)/at_truth.json

# the diagnosis' standard errors against 40 independent records of the same tool (minutes);
# CASES="dir ..." places those cases' bundles among the records
bench-scatter: fmus
	$(BIN)/python benchmarks/bench_scatter.py $(foreach c,$(CASES),--case $(c))

# the solver tolerance against the diagnosis' resolution: features at several rtol (minutes)
bench-tolerance: fmus
	$(BIN)/python benchmarks/bench_tolerance.py --explicit 1e-8

# hammer + JOINT at SPEED (bolted: until 25 kN preload; bar: the 1 s Table 1 test) -> results/<run id>/;
# without them, the speed and joint of configs/system.yaml; it builds the FMUs that are missing or stale
simulate: $(STAMP)
	$(BIN)/impactsim simulate $(if $(SPEED),--speed $(SPEED)) $(if $(JOINT),--joint $(JOINT))

# calibrate on medium (Table 1), predict slow and fast, bolted joint -> results/validation/
validate: fmus
	$(BIN)/impactsim validate --resume $(if $(JOINT),--joint $(JOINT))

# sim-to-real gap diagnosis of a case folder -> results/diagnosis/<case>/ (diagnosis.json, report.html)
CASE ?= ../shared/data/examples/ex_stribeck
# RESUME=1 continues an interrupted run from its checkpoint
diagnose: fmus
	$(BIN)/impactsim diagnose $(CASE) --out results/diagnosis/$(notdir $(abspath $(CASE))) $(if $(RESUME),--resume)

clean:
	rm -rf fmus/*.fmu fmus/.build build results
