# One command each: `make demo` (set up + one full episode) and `make test` (set up + tests).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# llama-cpp-python built for this CPU family without AMX tiles: the native build's AMX code
# crashes (SIGSEGV) on some x86-64 machines. Built once into a wheel cache, then reused.
LLAMA_VERSION := 0.3.36
LLAMA_CMAKE := -DGGML_NATIVE=OFF -DGGML_AVX2=ON -DGGML_FMA=ON -DGGML_F16C=ON \
  -DGGML_AMX_TILE=OFF -DGGML_AMX_INT8=OFF -DGGML_AMX_BF16=OFF
WHEELS := $(HOME)/.cache/relafford_drake/wheels

.PHONY: setup demo test test-all lint bench clean

$(STAMP): pyproject.toml
	@# Open3D needs libusb at import time; install it when we can (root, apt), else say so.
	@$(PY) -c "import ctypes.util,sys; sys.exit(0 if ctypes.util.find_library('usb-1.0') else 1)" \
	  || (command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ] && apt-get install -y -q libusb-1.0-0 >/dev/null) \
	  || echo "warning: libusb-1.0 is missing (Open3D needs it): install the libusb-1.0-0 package"
	@echo "set-up [1/4]: a virtual environment in $(VENV)"
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	@echo "set-up [2/4]: torch 2.13.0 (the CPU wheel)"
	$(BIN)/pip install -q torch==2.13.0
	@# Compile llama-cpp-python once, portable, into the wheel cache; the package's own
	@# install then takes that wheel (--find-links) instead of building the sdist again.
	@echo "set-up [3/4]: llama-cpp-python $(LLAMA_VERSION) (compiled once, minutes; then cached in $(WHEELS))"
	@ls $(WHEELS)/llama_cpp_python-$(LLAMA_VERSION)-*.whl >/dev/null 2>&1 || \
	  CMAKE_ARGS="$(LLAMA_CMAKE)" $(BIN)/pip wheel -q --no-cache-dir --no-deps \
	    llama-cpp-python==$(LLAMA_VERSION) -w $(WHEELS)
	@echo "set-up [4/4]: relafford-drake and its dependencies (Drake, Open3D, ...)"
	$(BIN)/pip install -q --find-links $(WHEELS) -e ".[dev,bench]"
	@touch $(STAMP)
	@echo "set-up: done"

setup: $(STAMP)

demo: $(STAMP)
	$(BIN)/relafford run "open the microwave door" --seed 0

test: $(STAMP)
	@# The recording test looks at a Meshcat recording in headless Chromium (Debian's
	@# chromium); installed when we can (root, apt), else that one test is skipped.
	@command -v chromium >/dev/null || (command -v apt-get >/dev/null && [ "$$(id -u)" = 0 ] \
	  && apt-get install -y -q chromium >/dev/null 2>&1) \
	  || echo "note: no chromium; tests/test_recording.py will be skipped"
	$(BIN)/python -m pytest -q

test-all: $(STAMP)
	$(BIN)/python -m pytest -q -m "slow or not slow"

lint: $(STAMP)
	$(BIN)/ruff check relafford_drake tests diagrams
	$(BIN)/ruff format --check relafford_drake tests diagrams

clean:
	rm -rf $(VENV) .pytest_cache
