site_name: pegvib_opt
site_description: Optimisation and design-space exploration for vibration-assisted robotic peg-in-hole assembly (after Liao, NJIT 1995)
repo_name: pegvib_opt
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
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
            show_root_full_path: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
            heading_level: 3
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
hooks:
  - docs/_hooks.py
nav:
  - Home: index.md
  - Chapter 2 — impact: chapter2.md
  - Chapter 3 — search: chapter3.md
  - Chapter 4 — engagement: chapter4.md
  - Search strategies: strategies.md
  - Co-design: codesign.md
  - Study files: study-files.md
  - Results you can trust: trust.md
  - Figures, tables, report: figures.md
  - Architecture: architecture.md
  - Python API: api.md
