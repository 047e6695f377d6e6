site_name: quadjax
site_description: >-
  A JAX-native quadcopter simulator and PPO trainer: a classical path-following controller, a learned policy that
  moves the next waypoint to dodge spheres it sees only through a LiDAR, one compiled program (after Carlsen 2023).
copyright: MIT licence. After Ø. Carlsen, Master's thesis, NTNU, 2023.

docs_dir: docs
exclude_docs: |
  /_hooks/

theme:
  name: material
  features:
    - navigation.tabs
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - navigation.footer
    - toc.follow
    - search.suggest
    - search.highlight
    - content.code.copy
    - content.code.annotate
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      primary: indigo
      accent: deep orange
      toggle:
        icon: material/weather-night
        name: Dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      primary: indigo
      accent: deep orange
      toggle:
        icon: material/weather-sunny
        name: Light mode
  icon:
    logo: material/quadcopter

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: true
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            show_if_no_docstring: true
            show_labels: false

hooks:
  - docs/_hooks/repo_links.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true
  - pymdownx.tabbed:
      alternate_style: true

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - concepts/index.md
      - Dynamics: concepts/dynamics.md
      - Path: concepts/path.md
      - Controller: concepts/controller.md
      - LiDAR: concepts/lidar.md
      - Actions: concepts/actions.md
      - Reward: concepts/reward.md
  - How-to guides:
      - Custom worlds: how-to/custom-worlds.md
      - A vmapped experiment: how-to/vmapped-experiment.md
      - A new encoder or action: how-to/new-encoder-or-action.md
      - Robustness sweeps: how-to/robustness-sweeps.md
      - Export a policy: how-to/export.md
      - Scaling out: how-to/scaling-out.md
  - Swarm: swarm.md
  - Results: results.md
  - Performance: performance.md
  - API reference:
      - reference/index.md
      - quadjax.sim: reference/sim.md
      - quadjax.worlds: reference/worlds.md
      - quadjax.env: reference/env.md
      - quadjax.agents: reference/agents.md
      - quadjax.swarm: reference/swarm.md
      - quadjax.evaluation: reference/evaluation.md
      - quadjax.training: reference/training.md
      - quadjax.export: reference/export.md
      - quadjax.runtime: reference/runtime.md
  - Changelog: changelog.md
