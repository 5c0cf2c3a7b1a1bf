# Documentation site: `.venv/bin/mkdocs build` (output in site/), `.venv/bin/mkdocs serve`
# to preview. Needs the docs extra: pip install -e ".[docs]". The navigation and the
# generated reference pages are made by docs/hooks.py; `python docs/build.py` also reruns
# the validation report and the gallery before building.
site_name: flexitube
site_description: Dynamics and stability of flexible tubes conveying fluid
docs_dir: docs
site_dir: site
theme:
  name: material
  font: false          # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  build.py
  generate_*.py
  gallery/*.toml
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
