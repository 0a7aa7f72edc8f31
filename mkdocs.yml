site_name: dualrotor-jax
site_description: Parametric studies of the nonlinear dynamics and thermal behaviour of a dual-rotor system's inter-shaft roller bearing, in JAX
repo_name: dualrotor-jax
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

# Every warning fails `mkdocs build --strict`: a link to a missing page or anchor, a
# page left out of the nav, an unresolved API cross-reference.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    not_found: warn
  links:
    not_found: warn

hooks:
  - docs/hooks.py   # generates the API reference, the performance table, the notebook page

markdown_extensions:
  - admonition
  - def_list
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

plugins:
  - search
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false          # rendered with its committed outputs; the tests execute it
      cache: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            heading_level: 3
            filters: ["!^_"]

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model: model.md
  - Studies and study files: studies.md
  - Analyses: analyses.md
  - Running long studies: long-studies.md
  - Numerics:
      - Float64, steps and windows: numerics.md
      - Convergence study: convergence.md
  - The paper's findings: findings.md
  - Calibration: calibration.md
  - Performance: performance.md
  - Example notebook: examples/slicing_a_study.ipynb
  - Glossary: glossary.md
  - API reference: api.md

# the hook and the generator are code, not pages
exclude_docs: |
  *.py
