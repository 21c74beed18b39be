# The two commands of the README: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck readme check bench demo weights weights-proc weights-navi-proc evaluate evaluate-honest evaluate-proc clean-demo

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# constraints.txt pins torch==2.13.0 (the CPU wheel) so no install pulls a CUDA build.
$(STAMP): $(BIN)/python pyproject.toml constraints.txt
	$(BIN)/pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

sessions/demo/manifest.json: | $(STAMP)
	$(BIN)/navviz simulate --route demo --out sessions/demo

demo: sessions/demo/manifest.json

run: $(STAMP) sessions/demo/manifest.json
	$(BIN)/python app.py --sessions sessions --session demo

test: $(STAMP)
	$(BIN)/python -m pytest -q --durations=20

lint: $(STAMP)
	$(BIN)/ruff check .

# mypy on navviz/ (settings in pyproject.toml's [tool.mypy])
typecheck: $(STAMP)
	$(BIN)/mypy

# Regenerate the README's figure blocks from reports/*.json (a test checks that they agree).
readme: $(STAMP)
	$(BIN)/python -m tools.readme_figures --write

# What CI runs: lint, type check, tests.
check: lint typecheck test

# Reproduce the shipped models (simulates sessions/train_0 .. train_11 if missing).
weights: $(STAMP)
	$(BIN)/python -m navviz.model.ship --jobs 4 --threads 1

# The retrain on the procedural worlds with whole-route instructions, plus the paper's recipe
# (docs/training.md); written beside, not over, the shipped weights.
weights-proc: $(STAMP)
	$(BIN)/python -m navviz.model.ship --layout proc-v1 --style whole --jobs 4 --threads 1 \
		--only basic rand_navi rand_per l1_only bce_only paper --sessions-dir sessions/proc \
		--work-dir artifacts/ship-proc --out artifacts/weights-proc

# rand_navi_proc (navviz/weights): rand_navi's recipe on the first 8 whole procedural training
# tours; half of rand_navi_ens, the closed loop's default (docs/training.md).
weights-navi-proc: $(STAMP)
	$(BIN)/python -m navviz.model.ship --layout proc-v1 --drives 8 --only rand_navi --as rand_navi_proc \
		--threads 2 --sessions-dir sessions/proc_full --work-dir artifacts/ship-proc-ahead --out navviz/weights

sessions/test_0/manifest.json: | $(STAMP)
	$(BIN)/navviz simulate --route test --world-seed 0 --drive-seed 100 --out sessions/test_0

# The paper's tables on the held-out test drive (reports/test_0.md, .csv, .json).
evaluate: $(STAMP) sessions/test_0/manifest.json
	$(BIN)/navviz evaluate --sessions sessions/test_0 --stride 10 --out reports/test_0.md

# The honest evaluation (docs/evaluation.md) of the shipped weights on the legacy test drive.
evaluate-honest: $(STAMP) sessions/test_0/manifest.json
	$(BIN)/navviz evaluate --sessions sessions/test_0 --stride 10 --honest --out reports/test_0_honest.md

PROC_TEST := sessions/proc_test_3000 sessions/proc_test_3001 sessions/proc_test_3002
sessions/proc_test_%/manifest.json: | $(STAMP)
	$(BIN)/navviz simulate --layout proc-v1 --route test --world-seed $* --drive-seed 100 --out sessions/proc_test_$*

# The procedural test worlds (report only; STYLE=whole and WEIGHTS=artifacts/weights-proc after the retrain).
STYLE ?= ahead
WEIGHTS ?=
evaluate-proc: $(STAMP) $(addsuffix /manifest.json,$(PROC_TEST))
	$(BIN)/navviz evaluate --sessions $(PROC_TEST) --stride 40 --honest --style $(STYLE) \
		$(if $(WEIGHTS),--weights $(WEIGHTS)) --out reports/proc_test_$(STYLE).md

bench: $(STAMP)
	$(BIN)/python -m bench

clean-demo:
	rm -rf sessions/demo
