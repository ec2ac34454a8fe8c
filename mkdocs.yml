site_name: rodnlp
site_description: Large bending and twisting of an anisotropic Kirchhoff rod in a fluid flow
repo_name: rodnlp
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: teal
  font: false          # no web fonts: the site works offline
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Forward solves and sweeps: guide/forward.md
      - Specimens and units: guide/specimens.md
      - Graded rods: guide/graded.md
      - Stability and modes: guide/stability.md
      - Motion in time: guide/simulation.md
      - Limit cycles (flutter): guide/flutter.md
      - Sensitivities: guide/sensitivities.md
      - Design: guide/design.md
      - Continuation and bifurcations: guide/continuation.md
      - Calibration: guide/calibration.md
      - Studies on Dask: guide/studies.md
      - Reproducing the article: guide/reproduce.md
      - Plots: guide/plotting.md
      - Output files: guide/outputs.md
      - The command line: guide/cli.md
      - Limits and errors: guide/limits.md
  - The model: model.md
  - How the numbers are computed: numerics.md
  - Examples: examples/index.md
  - API reference:
      - Overview: api/index.md
      - Solving: api/solve.md
      - Scenes and specimens: api/scene.md
      - Results: api/results.md
      - Stability, motion and sensitivities: api/analysis.md
      - Design and calibration: api/design.md
      - Plots: api/plot.md
      - Options and errors: api/options.md
  - Benchmarks: benchmarks.md
  - Changelog: changelog.md
hooks:
  - docs/hooks/gallery.py
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
not_in_nav: |
  /examples/[0-9]*.md
exclude_docs: |
  hooks/
  examples/*.py
