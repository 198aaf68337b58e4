# The same gates as CI (.ci/run): lint, format, types. Install: pip install pre-commit &&
# pre-commit install. Run on everything: pre-commit run --all-files.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: system
        types: [python]
      - id: mypy
        name: mypy pinuam
        entry: mypy pinuam
        language: system
        pass_filenames: false
        types: [python]
