# Set-up and the two everyday commands. `make run` and `make test` create .venv on first use.
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin

# litellm must not fetch its cost map at import; llama.cpp threads must not spin beside
# Fast Downward; llama-cpp-python's default native build crashed here, this one runs.
export LITELLM_LOCAL_MODEL_COST_MAP := True
export OMP_WAIT_POLICY := PASSIVE
export CMAKE_ARGS ?= -DGGML_NATIVE=OFF -DGGML_AVX2=ON -DGGML_FMA=ON -DGGML_F16C=ON -DGGML_AVX512=OFF -DGGML_AMX_TILE=OFF -DGGML_AMX_INT8=OFF -DGGML_AMX_BF16=OFF

.PHONY: install run test test-fast benchmarks clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip setuptools wheel
	$(BIN)/pip install -e '.[all]'
	@command -v java >/dev/null || echo "warning: java not found; the enhsp planner needs Java 17 (apt-get install openjdk-17-jre-headless)"
	touch $@

install: $(VENV)/.installed

run: $(VENV)/.installed
	$(BIN)/aa run configs/default.yaml

test: $(VENV)/.installed
	$(BIN)/python -m pytest

# the tests not marked slow (a few seconds each at most): for the edit-test loop
test-fast: $(VENV)/.installed
	$(BIN)/python -m pytest -m "not slow"

benchmarks: $(VENV)/.installed
	$(BIN)/python benchmarks/planning.py
	$(BIN)/python benchmarks/anticipation.py

clean:
	rm -rf $(VENV) runs .pytest_cache
