site_name: fragdem
site_description: 2-D plane-strain deformable discrete elements for fragmenting geomaterials
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
exclude_docs: |
  study/make_study.py
  study/mesh-objectivity/make_study.py
  runs/
nav:
  - Home: index.md
  - Using fragdem: usage.md
  - Run directories, checkpoints, sweeps: runs.md
  - Python API: api.md
  - Mesh files: meshes.md
  - The Brazilian disc: brazilian-disc.md
  - A tunnel under in-situ stress: tunnel.md
  - Uniaxial compression between platens: ucs.md
  - Direct tension: direct-tension.md
  - Model and numerical choices: model.md
  - Verification: verification.md
  - Performance: performance.md
  - The Figs 3 and 4 study: study/study.md
  - Study notes: study/notes.md
  - Mesh objectivity, the paper against cohesive cracks: study/mesh-objectivity/study.md
  - Mesh objectivity, notes: study/mesh-objectivity/notes.md
  - Internal contracts: contracts.md
