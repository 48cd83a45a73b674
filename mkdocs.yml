site_name: drake-mlmpc
site_description: Disturbance-aware motion planning and control of quadrotors on Drake
docs_dir: docs
site_dir: out/site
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
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: null
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
nav:
  - Home: index.md
  - The library: library.md
  - Tutorial: tutorial.md
  - Your own flights: flight-logs.md
  - The house: architecture.md
  - The paper:
      - The learned disturbance model: model.md
      - The contraction metric and the CBAC: ccm.md
      - The ML-MPC and the experiments: experiments.md
      - The paper in the code: paper-map.md
      - Conventions and open choices: paper.md
  - Results:
      - Evaluation: evaluation.md
      - The tube: tube.md
      - Faults and campaigns: campaigns.md
      - Performance: performance.md
      - Open points: open-points.md
  - Reference:
      - Command line: cli.md
      - Glossary of the tables: glossary.md
      - API: api.md
      - Tests: tests.md
exclude_docs: |
  generate.py
