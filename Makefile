# The two commands of the README: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench demo clean-demo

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
	$(BIN)/python -m pytest -q

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m bench

clean-demo:
	rm -rf sessions/demo
