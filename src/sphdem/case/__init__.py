"""Case files: the typed schema, loading and the built-in cases."""
from .schema import Case, CaseError, load_case, builtin_case_names, builtin_case_path, apply_overrides  # noqa: F401
