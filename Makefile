# The whole setup on a fresh machine is `make demo` or `make test`: each creates .venv,
# installs pcvcc into it (editable, with the test extras) and then does its job. Both are
# idempotent: the install reruns only when pyproject.toml changes.

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test install clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/pcvcc run ok-straight --backend c

test: $(STAMP)
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) results build
