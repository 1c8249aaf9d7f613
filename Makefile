# The two commands of README: `make serve` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
EXTRAS ?= train,eval,dev

.PHONY: install test serve openapi grpc-stubs bench-data sample evaluate evaluate-small clean-venv

$(STAMP): requirements.lock requirements-eval.lock requirements-nodeps.txt pyproject.toml scripts/install-system-deps.sh
	scripts/install-system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# requirements.lock pins every package (torch==2.13.0, the CPU build); the project itself adds none.
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet -r requirements-eval.lock
	$(PY) -m pip install --quiet --no-deps -r requirements-nodeps.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

install: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

# Serves the bundled model on 127.0.0.1:8000 (override with SSCL_HOST / SSCL_PORT, see README).
serve: $(STAMP)
	$(PY) -m service

openapi: $(STAMP)
	$(PY) -m service.openapi

grpc-stubs: $(STAMP)
	$(PY) -m grpc_tools.protoc -I openapi --python_out=service/grpc_gen --grpc_python_out=service/grpc_gen openapi/grasp.proto
	sed -i 's/^import grasp_pb2 as grasp__pb2/from service.grpc_gen import grasp_pb2 as grasp__pb2/' service/grpc_gen/grasp_pb2_grpc.py

bench-data: $(STAMP)
	$(PY) -m model.data bench

# Rebuild the committed sample views under tests/data/sample (deterministic).
sample: $(STAMP)
	$(PY) -m model.data sample --out tests/data/sample

# The whole evaluation (issue #7): AP vs peers, ablations, simulated robot; report in results/eval.
evaluate: $(STAMP)
	$(PY) -m model.evaluation --out results/eval

evaluate-small: $(STAMP)
	$(PY) -m model.evaluation --small --out results/eval-small

clean-venv:
	rm -rf $(VENV)
