# The two commands of README: `make serve` and `make test` do all the set-up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
LOCKS := requirements/serve.lock requirements/train.lock requirements/eval.lock requirements/dev.lock

.PHONY: install test image-test lint format serve openapi grpc-stubs bench-data sample evaluate evaluate-small clean-venv

# The host venv has every group (serving, training, evaluation, development); the service image
# installs requirements/serve.lock alone. The locks pin every package (torch==2.13.0, the CPU
# build); the project itself adds none.
$(STAMP): $(LOCKS) requirements/eval-nodeps.txt pyproject.toml scripts/install-system-deps.sh
	scripts/install-system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet $(addprefix -r ,$(LOCKS))
	$(PY) -m pip install --quiet --no-deps -r requirements/eval-nodeps.txt
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

install: $(STAMP)

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

# Builds the service image with podman and smoke-tests it (README: Container); root, 2-5 minutes.
image-test: $(STAMP)
	PYTHON=$(abspath $(PY)) scripts/image_test.sh

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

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

# Rebuild the committed sample views under model/data/sample (deterministic).
sample: $(STAMP)
	$(PY) -m model.data sample --out model/data/sample

# The whole evaluation (issue #7): AP vs peers, ablations, simulated robot; report in results/eval.
evaluate: $(STAMP)
	$(PY) -m model.evaluation --out results/eval

evaluate-small: $(STAMP)
	$(PY) -m model.evaluation --small --out results/eval-small

clean-venv:
	rm -rf $(VENV)
