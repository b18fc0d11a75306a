# pre-commit install  (once, in the .venv), then every commit runs these on the changed files.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: .venv/bin/ruff format
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
      - id: protos
        name: generated protobuf modules are up to date
        entry: .venv/bin/python -m tools.gen_protos --check
        language: system
        files: ^sat_replay/log/(schemas|pb)/
        pass_filenames: false
