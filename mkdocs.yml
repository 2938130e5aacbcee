site_name: relay-gym
site_description: >-
  The relay game of a small UAV swarm (Persson et al.): a batched multi-agent RL benchmark with
  Gymnasium, PettingZoo, Stable-Baselines3 and TorchRL views, the paper's baseline, a planner and
  an evaluation harness.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  scripts/
  hooks/
  data/
  generated/
  sweep_demo/report.md
  sweep_reduced_iso/report.md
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
hooks:
  - docs/hooks/nav_pages.py
  - docs/hooks/cli_reference.py
  - docs/hooks/module_table.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.tabbed:
      alternate_style: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
validation:
  nav:
    omitted_files: info
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Install: install.md
  - The game: game.md
  - Views:
      - Gymnasium: views/gymnasium.md
      - PettingZoo: views/pettingzoo.md
      - Stable-Baselines3: views/sb3.md
      - TorchRL and BenchMARL: views/torchrl.md
      - Watching an episode: views/rendering.md
  - Training:
      - relay-train: relay-train.md
      - Training runs: training.md
      - Training guarantees: guarantees_train.md
      - Learners: probes.md
      - One policy for every K: scaling.md
  - Evaluation:
      - relay-eval: evaluation.md
      - Sweeps: sweep.md
      - A sweep's report: sweep_demo/report.md
      - The reduced study: sweep_reduced_iso/report.md
      - Clusters: cluster.md
  - Policies:
      - Baseline: baseline.md
      - Planner: planner.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Guarantees: guarantees.md
  - Reference:
      - API: api.md
      - CLI: cli.md
      - Layout: layout.md
  - Citing and changes: about.md
