"""rodnlp's version (also in pyproject.toml)."""

VERSION = "0.2.0"
