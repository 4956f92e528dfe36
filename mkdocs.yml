site_name: comfortkit
site_description: Measure and fix the viewing comfort of stereoscopic 3D video.
docs_dir: docs
strict: true
exclude_docs: |
  _hooks/
hooks:
  - docs/_hooks/rest_roles.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Analyse: analyse.md
  - Stereo QC: qc.md
  - Reposition and recipes: reposition.md
  - Subtitles in depth: subtitles.md
  - Formats: formats.md
  - Report and editor files: report.md
  - Catalogues, workers and clusters: scale.md
  - Errors and broken input: errors.md
  - Matchers, bench and train: matchers.md
  - Python API:
      - Overview: api/index.md
      - comfortkit: api/comfortkit.md
      - AnalysisSettings: api/settings.md
      - Analysis: api/analysis.md
      - Display: api/display.md
      - Recipes: api/recipe.md
      - Matchers: api/matchers.md
      - Synthetic clips: api/synth.md
      - ZDPShift benchmark: api/zdpshift.md
  - Architecture: architecture.md
  - Benchmarks: benchmarks.md
  - Science: science.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            merge_init_into_class: true
            show_if_no_docstring: false

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
