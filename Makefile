# Two commands set everything up on a fresh machine:
#   make demo   creates .venv, installs lammpsgran, runs the embedded couette scene with a report
#   make test   the same set-up, then the whole test suite (real LAMMPS, no mocks)
# Installs come from constraints.txt (a lock of tested versions): a new machine gets the same
# bits. `make test-latest` proves the newest versions pyproject.toml allows pass too.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.installed
LOCK    := constraints.txt
EXTRAS  := test,docs

.PHONY: demo docs test test-fast test-latest architecture browser test-browser bench install lock clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml setup.py $(LOCK) | $(BIN)/python
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e '.[$(EXTRAS)]'
	@# gran/ciamarra, the exact Ciamarra law for LAMMPS (~1 s with g++); without a compiler
	@# ciamarra runs fall back to the gran/hooke mapping, with a warning
	$(BIN)/lammpsgran plugin build --quiet || echo "warning: gran/ciamarra not built (see above)"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/lammpsgran demo --out demo-out

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup tests

# the documentation site, docs/_build/html/index.html (works from file://, offline): warnings are
# errors and every cross-reference must resolve (-n); tests/docs/test_build.py builds it too
docs: $(STAMP)
	$(BIN)/python -m sphinx -b html -W --keep-going -n -q docs docs/_build/html

# the unit layer: no LAMMPS (the NumPy engine's runs included), nothing slow; a test that
# starts LAMMPS unmarked, in process or in a child, fails (tests/conftest.py)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 --dist loadgroup -m "not lammps and not slow" tests

# no import cycle, layers import downwards, only the laws know model names
architecture: $(STAMP)
	$(BIN)/python -m pytest -q tests/architecture

# headless Chromium (Debian's package) for tests/report/test_browser.py, which make test
# skips, saying why, when it is absent
browser:
	@command -v chromium >/dev/null || { apt-get update -qq && apt-get install -y -qq chromium; }

test-browser: $(STAMP) browser
	$(BIN)/python -m pytest -q tests/report/test_browser.py

# the newest versions the constraints in pyproject.toml allow, in a venv of its own, no lock
test-latest:
	rm -rf .venv-latest
	$(PY) -m venv .venv-latest
	.venv-latest/bin/python -m pip install --quiet --upgrade pip
	.venv-latest/bin/python -m pip install --quiet --upgrade -e '.[$(EXTRAS)]'
	.venv-latest/bin/python -m pytest -n 2 --dist loadgroup tests

# re-resolve constraints.txt from the newest allowed versions (then run make test)
lock:
	rm -rf .venv-lock
	$(PY) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[$(EXTRAS)]'
	{ sed -n '1,3p' $(LOCK); .venv-lock/bin/python -m pip freeze --exclude-editable \
	  | grep -vi '^lammpsgran'; } > $(LOCK).new && mv $(LOCK).new $(LOCK)
	rm -rf .venv-lock

bench: $(STAMP)
	for f in bench/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) .venv-latest .venv-lock demo-out runs .pytest_cache docs/_build docs/reference/api/generated docs/_generated
