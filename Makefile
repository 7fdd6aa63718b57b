# The two set-up commands of the README: `make demo` and `make test`.
# Each creates .venv when missing and (re)installs the project only when pyproject.toml changed.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= runs/demo
# Where torch comes from: empty (the default) is pip's configured index; elsewhere, on a
# machine without a GPU, PyTorch's CPU index (PyPI's Linux torch is the CUDA build):
#   make test TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu
TORCH_INDEX_URL ?=

.PHONY: demo test bench lint clean browser docs

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# torch first (from TORCH_INDEX_URL when set), so the project's install keeps that build.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet torch==2.13.0$(if $(TORCH_INDEX_URL), --index-url $(TORCH_INDEX_URL))
	$(BIN)/python -m pip install --quiet -e '.[test,docs]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/prefenvs demo --out $(OUT)

# -n auto: one pytest-xdist worker per core (tests/conftest.py gives each one torch thread);
# loadgroup keeps the files with an expensive module fixture on one worker each
test: $(STAMP) browser
	$(BIN)/python -m pytest -q -n auto --dist loadgroup

# The labelling page's tests drive Debian's Chromium; install it when missing (fails loudly
# without apt, so CI never skips the browser test silently).
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
browser:
	@[ -x /usr/bin/chromium ] && [ -x /usr/bin/chromedriver ] || { \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq chromium chromium-driver; }

# The reference documentation (Sphinx, warnings are errors): open docs/_build/html/index.html.
docs: $(STAMP)
	$(BIN)/sphinx-build -W --keep-going -q -b html docs docs/_build/html
	@echo "docs built: open docs/_build/html/index.html"

bench: $(STAMP)
	$(BIN)/python bench/elmap.py

lint: $(STAMP)
	$(BIN)/ruff check prefenvs agents oracles tests bench tools examples

clean:
	rm -rf $(VENV) runs build *.egg-info docs/_build
