# The two commands of README: `make serve` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
EXTRAS ?= train,eval,dev

.PHONY: install test serve bench-data sample clean-venv

$(STAMP): requirements.lock pyproject.toml scripts/install-system-deps.sh
	scripts/install-system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# requirements.lock pins every package (torch==2.13.0, the CPU build); the project itself adds none.
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

serve:
	@echo "The grasp service is not implemented yet (issue: the grasp service); nothing to serve." >&2
	@exit 1

bench-data: $(STAMP)
	$(PY) -m model.data bench

# Rebuild the committed sample views under tests/data/sample (deterministic).
sample: $(STAMP)
	$(PY) -m model.data sample --out tests/data/sample

clean-venv:
	rm -rf $(VENV)
