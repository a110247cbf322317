# The manual: `scripts/docs.sh` runs the examples (docs/_generated/) and builds it into site/.
site_name: boomkit
site_description: Static deflection and compensation of booms with long flexible links
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  # No web fonts: the build and the pages work offline.
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest
  palette:
    primary: blue grey

extra_css:
  - stylesheets/extra.css

hooks:
  - scripts/docs_hooks.py

plugins:
  # The search index is built locally; material's social cards and privacy plugin,
  # which fetch from the network, stay off.
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      # Example output comes from the run (scripts/docs_outputs.py), never by hand:
      # a missing file fails the build.
      base_path: [docs/_generated, examples, .]
      check_paths: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

exclude_docs: |
  _generated/*.txt

nav:
  - Home: index.md
  - Tutorial, your own boom: tutorial.md
  - Examples: examples.md
  - How-to:
      - One pose: howto/pose.md
      - Pose studies and plots: howto/study.md
      - The worst case: howto/worst.md
      - Compensation: howto/compensation.md
      - Targets and paths: howto/targets.md
      - Viewing a boom: howto/view.md
      - Inclinometers: howto/inclinometers.md
      - Calibration: howto/calibration.md
      - Design sweeps: howto/sweeps.md
      - Studies on a Dask cluster: howto/dask.md
      - Studies to Parquet: howto/parquet.md
  - Reference:
      - Command line: reference/cli.md
      - Python API tour: python.md
      - API:
          - Boom and load: reference/api/boom.md
          - Load cases: reference/api/loads.md
          - Results: reference/api/results.md
          - Compensation, targets, sensors: reference/api/solvers.md
          - Calibration: reference/api/calibration.md
          - Booms from specs: reference/api/generator.md
          - Theories: reference/api/theories.md
          - Errors: reference/api/errors.md
      - File formats: reference/file-formats.md
      - Conventions: reference/conventions.md
      - Bad input: reference/bad-input.md
  - Background:
      - The model: background/model.md
      - Two theories: background/theories.md
      - Validation: background/validation.md
      - Reproducing the paper: background/paper.md
      - The paper's report: paper/report.md
      - Performance: background/performance.md
  - Development:
      - Layout and CI: development.md
      - Adding a load kind: developer.md
