# rsl_bridge: the two commands that set everything up on a fresh machine with Python 3.11:
#   make demo   translate the sample shaders and render them headless (pictures in demo_out/)
#   make test   every test, with the real Cycles from the bpy wheel
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: venv test lint demo bench extension samples fuzz fuzz-programs clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# compat: the checkout as a plain path line in a .pth file, not setuptools' import-hook
	# finder, which every Python start of the venv would import (about 12 ms each);
	# setuptools calls compat transitional, so where a later one refuses it, the default
	$(PY) -m pip install -q -e '.[blender,images,dev]' --config-settings editable_mode=compat \
	  || $(PY) -m pip install -q -e '.[blender,images,dev]'
	touch $(STAMP)

venv: $(STAMP)

lint: $(STAMP)
	$(VENV)/bin/ruff check rsl_bridge tests bench sample_blends scripts

test: $(STAMP)
	$(VENV)/bin/ruff check rsl_bridge tests bench sample_blends scripts
	$(PY) -m pytest -q

demo: $(STAMP)
	$(PY) -m rsl_bridge.demo --out demo_out

# generated RSL programs against Cycles and the reference (tests/genprog.py); CASES=N
# (part of `make fuzz`)
fuzz-programs: $(STAMP)
	cd tests && ../$(PY) genprog.py --cases $(or $(CASES),20000) --report ../fuzz_programs.json

bench: $(STAMP)
	$(PY) bench/run.py

# the mutation fuzzer over the test shaders (rsl_bridge/fuzz.py); results in fuzz_out/
FUZZ_CASES ?= 100000
fuzz: $(STAMP)
	$(PY) -m rsl_bridge.fuzz --cases $(FUZZ_CASES) --jobs 2 --out fuzz_out
	$(MAKE) fuzz-programs

extension: $(STAMP)
	$(PY) -m rsl_bridge.build_extension --out dist

samples: $(STAMP)
	$(PY) sample_blends/make_samples.py

clean:
	rm -rf demo_out dist build fuzz_out .pytest_cache
