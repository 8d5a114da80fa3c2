# The manual as a site: `make docs` builds it into build/site/ (warnings are errors). The API
# reference pages are generated from the package tree by docs/_hooks/pages.py, which also adds
# any docs/*.md page the nav below does not list (into its section by PLACES, else under "More").
site_name: pcvcc
site_description: A code-generated velocity controller for double-arm mobile robots (PCVCC, DNN solver)
docs_dir: docs
site_dir: build/site
strict: true
# a link to a page or heading that does not exist is a warning, so an error under strict
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
exclude_docs: |
  _hooks/
nav:
  - Home: index.md
  - Install: install.md
  - Command line and Python API: usage.md
  - Your arm: your-arm.md
  - Your task: your-task.md
  - Your firmware:
      - The interface, the generated C, faults: your-firmware.md
      - The generated files and what they are made from: generated-files.md
  - FMU and system:
      - The controller as an FMU: fmu.md
      - The controller, the plant and the system: system.md
  - Sensors and robustness:
      - Plants, estimator, campaign: sensors.md
      - What each row must do, the campaign's grids, exit codes: robustness.md
      - Lagging, noisy servos: actuators.md
  - Physics (MuJoCo):
      - The robot in MuJoCo: physics.md
  - Performance:
      - Benchmarks and microcontrollers: benchmarks.md
      - How the step's C is written, and what it costs: performance.md
  - Theory: theory.md
  - Results: results.md
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/_hooks/pages.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          # the installed package's layout (model/ and codegen/ as pcvcc.model, pcvcc.codegen), laid
          # out by the hook
          paths: [build/api-src]
          options:
            show_source: false
            show_root_heading: true
            docstring_style: null
markdown_extensions:
  - tables
  - attr_list
  - admonition
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
# MathJax from the site itself (docs/_hooks/pages.py copies the django-static-mathjax package's),
# so the pages need no network when they are read
extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-mml-chtml.js
