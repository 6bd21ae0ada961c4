site_name: crs-gym
site_description: >-
  A Gymnasium/PyBullet environment of the CRS A460 arm driven by motor voltages, with the
  controllers of "On-line Dynamic Model Learning for Manipulator Control".
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
hooks:
  - docsite/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Install and run: install.md
  - Quick start: quickstart.md
  - User guide:
      - The environment: guide/env.md
      - Plants: guide/plants.md
      - Agents: guide/agents.md
      - LWPR: guide/lwpr.md
      - Learners: guide/learners.md
      - Residual policy: guide/residual.md
      - Sweeps: guide/sweeps.md
      - Sweep-file reference: guide/sweep-file.md
      - Results store: guide/store.md
  - Tutorials:
      - Your own agent: tutorials/own-agent.md
      - Your own learner: tutorials/own-learner.md
      - SB3 training on the env: tutorials/sb3.md
      - A sweep on a Ray cluster: tutorials/ray-cluster.md
  - Reproduction:
      - Overview: reproduction/index.md
      - The paper plant: reproduction/paper.md
      - What it shows: reproduction/analysis.md
      - The ideal plant: reproduction/ideal.md
      - Identifiability: reproduction/identifiability.md
      - Sensitivity: reproduction/sensitivity.md
      - Sensitivity variants: reproduction/sensitivity-variants.md
      - Sensitivity, Table 1: reproduction/sensitivity-table1.md
      - The preset's fit: reproduction/preset-fit.md
      - Calibration (earlier default): reproduction/calibration.md
      - Re-identification: reproduction/refit.md
      - Motor babbling's model: reproduction/babbling-model.md
  - Benchmarks:
      - Overview: benchmarks/index.md
      - Benchmark files: benchmarks/measured.md
      - LWPR accuracy: benchmarks/lwpr-cross.md
      - Learners: benchmarks/learners.md
      - Sweeps, Tc = 8 s: benchmarks/sweep.md
      - Sweeps, Tc = 2 s: benchmarks/sweep-short.md
  - CLI reference: cli.md
  - API reference:
      - crs_gym: api/crs_gym.md
      - agents: api/agents.md
      - agents.lwpr and agents.issgpr: api/learners.md
      - agents.experiments: api/experiments.md
  - Layout and layers: layout.md
