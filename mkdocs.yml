site_name: ancf
site_description: Planar ANCF beam structures with slope discontinuities at rigid joints
docs_dir: docs
site_dir: build/site
theme: readthedocs
strict: true
nav:
  - Overview: index.md
  - Choosing a joint method: joint-methods.md
  - Theory: theory.md
  - Structures in space: space.md
  - Model files and outputs: model-file.md
  - The reference study: paper.md
  - Parameter studies: sweep.md
  - Architecture: architecture.md
  - Performance: performance.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
hooks:
  - docs/site/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            docstring_style: numpy
            members_order: source
            show_root_heading: true
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
exclude_docs: |
  site/
