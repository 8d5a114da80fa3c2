# The whole setup on a fresh machine is `make demo` or `make test`: each creates .venv,
# installs pcvcc into it (editable, with the test and docs extras) and then does its job. Both are
# idempotent: the install reruns only when pyproject.toml changes.

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# The Cortex-M toolchain and emulator of the MCU tests (Debian packages): installed by `make test`
# when missing and run as root with apt; elsewhere those tests skip, naming these packages.
MCU_PACKAGES := gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
# MuJoCo's offscreen renderer (the MuJoCo plant's animation): EGL with Mesa, or OSMesa. Installed
# the same way when missing; elsewhere the animation is skipped with one line and the figures written.
RENDER_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6

# `make test` runs the test files in parallel, one worker per core (pytest-xdist; a test file
# stays on one worker, so its module fixtures are made once; the slow session builds are shared
# between the workers through a lock, tests/conftest.py). TEST_WORKERS=1 runs them in one process.
TEST_WORKERS ?= auto

.PHONY: demo test docs install clean mcu-toolchain renderer

install: $(STAMP)

# setuptools ends every editable install of a package-dir layout with an InformationOnly note
# ("Editable installation ... folders with the same name as your package"): nothing is wrong,
# and a quiet install should look like one (every other warning still shows). The comments
# stand outside the recipe, where make does not echo them.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -e '.[test,docs]'
	touch $(STAMP)

demo: $(STAMP) renderer
	$(VENV)/bin/pcvcc run ok-straight --backend c

test: $(STAMP) mcu-toolchain renderer
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

# the manual (docs/*.md, the API reference from the docstrings) as a site in build/site/; a
# warning fails the build (mkdocs.yml: strict). NO_MKDOCS_2_WARNING: mkdocs-material's banner about
# its successor, printed on every build, says nothing about this site
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --quiet
	@echo "the docs are in build/site/ (open build/site/index.html)"

renderer:
	@if ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa.so.0' || ldconfig -p 2>/dev/null | grep -q 'libOSMesa.so'; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing $(RENDER_PACKAGES)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
	        $(RENDER_PACKAGES) >/dev/null; \
	else echo "note: the MuJoCo animation will be skipped: install the Debian packages $(RENDER_PACKAGES)"; fi

mcu-toolchain:
	@if command -v arm-none-eabi-gcc >/dev/null 2>&1 && command -v qemu-system-arm >/dev/null 2>&1 && \
	    [ -f "$$(arm-none-eabi-gcc -print-file-name=libm.a)" ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing $(MCU_PACKAGES)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
	        $(MCU_PACKAGES) >/dev/null; \
	else echo "note: the MCU tests will skip: install the Debian packages $(MCU_PACKAGES)"; fi

clean:
	rm -rf $(VENV) results build
