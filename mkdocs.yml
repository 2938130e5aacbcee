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
extra_css:
  - stylesheets/extra.css
hooks:
  - docs/hooks/nav_pages.py
  - docs/hooks/cli_reference.py
  - docs/hooks/defaults_table.py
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
  - Tutorials:
      - A first game: tutorials/first-game.md
      - A first training and evaluation: tutorials/first-training.md
      - A scaling study in five commands: tutorials/scaling-study.md
  - How-to guides:
      - Install: install.md
      - Train each algorithm: relay-train.md
      - Warm start or from scratch: howto/warm-start.md
      - Resume a run: howto/resume.md
      - Sweep on one machine: sweep.md
      - Sweep on a Ray cluster: cluster.md
      - Export to marl-eval and rliable: howto/interop.md
      - Watch an episode: views/rendering.md
      - Extend relay-gym: extending.md
  - Reference:
      - The game: game.md
      - Views:
          - Gymnasium: views/gymnasium.md
          - PettingZoo: views/pettingzoo.md
          - Stable-Baselines3: views/sb3.md
          - TorchRL and BenchMARL: views/torchrl.md
      - relay-eval: evaluation.md
      - Settings and defaults: training.md
      - File formats: formats.md
      - Guarantees: guarantees.md
      - CLI: cli.md
      - API: api.md
      - Layout: layout.md
  - Explanation:
      - Baseline: baseline.md
      - Planner: planner.md
      - Training aids: explanation/aids.md
      - Statistics: explanation/statistics.md
  - Results:
      - Results: results.md
      - Benchmarks: benchmarks.md
      - The paper's figures: paper.md
  - Citing and changes: about.md
