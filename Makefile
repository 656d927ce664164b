# The two commands of the README: `make demo` and `make test`. Both create the
# virtual environment .venv/ when it is missing (through `make setup`).
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.setup-done

.PHONY: setup demo test lint typecheck unit bench colcon clean figures

setup: $(STAMP)

$(STAMP): scripts/setup_venv.sh requirements/constraints.txt requirements/ros.txt requirements/dev.txt setup.py package.xml
	bash scripts/setup_venv.sh
	touch $@

demo: setup
	$(VENV)/bin/thrust-estimator demo

lint: setup
	$(PY) -m ruff check thrust_estimator test benchmarks scripts
	$(PY) -m ruff format --check thrust_estimator test benchmarks scripts

typecheck: setup
	$(PY) -m mypy

unit: setup
	$(PY) -m pytest -q -n 2

test: lint typecheck unit

bench: setup
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

# The figures of the docs (docs/img/): the reports of the recordings in bags/ and the estimator figure.
figures: setup
	PYTHONPATH=. $(PY) scripts/make_figures.py

colcon: setup
	$(VENV)/bin/colcon build --base-paths . --build-base build --install-base install

clean:
	rm -rf build install log .pytest_cache .mypy_cache .ruff_cache
