# chainedform: two commands on a fresh machine (Python 3.11, no venv yet).
#   make demo   - reproduce the paper's example, write its figure, print the check
#   make test   - ruff, mypy, pytest (with hypothesis), every example (headless) and the docs site
#   make docs   - build the documentation site strictly (every example executed) into build/site
#   make figures - regenerate the figures that the README and docs show
#   make bench  - the benchmark tables (long campaigns live here, not in the tests)
#   make test-all - the suite from the built wheel on Python 3.11, 3.12 and 3.13, once with
#                 only the core dependencies, and the installed CLI (scripts/test_matrix.sh)

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
export MPLBACKEND := Agg

.PHONY: demo test test-all lint typecheck pytest examples bench docs figures clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# Stamps re-run the install whenever pyproject.toml changes.
$(VENV)/.installed: pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(VENV)/.installed-dev: pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $@ $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/chainedform reproduce --out paper_example.png

test: $(VENV)/.installed-dev lint typecheck pytest examples docs

lint: $(VENV)/.installed-dev
	$(VENV)/bin/ruff check src tests examples benchmarks
	$(VENV)/bin/ruff format --check src tests examples benchmarks

typecheck: $(VENV)/.installed-dev
	$(VENV)/bin/mypy

pytest: $(VENV)/.installed-dev
	$(PY) -m pytest -q

examples: $(VENV)/.installed-dev
	@set -e; for f in examples/*.py; do echo "== $$f"; (cd examples && ../$(PY) $$(basename $$f)); done

# Virtual environments in .venvs/, reused between runs; the wheel is rebuilt every time.
test-all:
	bash scripts/test_matrix.sh

# The comparison campaign also writes docs/comparison.md and the tables of docs/tools.md.
bench: $(VENV)/.installed-dev
	@set -e; for f in benchmarks/*.py; do echo "== $$f"; \
	  case $$f in */compare.py) $(PY) $$f --problems 1000 --docs --no-progress;; *) $(PY) $$f;; esac; \
	done

# The documentation site (mkdocs.yml, sources in docs/): strict, so a broken example,
# link or API reference fails the build.
docs: $(VENV)/.installed-dev
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

# Regenerates the figures that the README and docs show.
figures: $(VENV)/.installed-dev
	$(VENV)/bin/chainedform reproduce --out docs/figures/paper_example.png --path-out docs/figures/paper_path.png
	$(VENV)/bin/chainedform vehicle hovercraft --start -1.5,0.6,0 --goal 0,0,0 --phase-duration 2 --switch-value -0.5 --frame docs/figures/hovercraft_frame.png --frame-time 3.2

clean:
	rm -rf $(VENV) .venvs build dist .pytest_cache .mypy_cache .ruff_cache .hypothesis
