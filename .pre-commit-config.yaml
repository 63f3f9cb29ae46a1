# ruff on every commit: `pip install pre-commit && pre-commit install` (CI runs the same check as `make lint`).
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
