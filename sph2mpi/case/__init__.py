"""Case files: YAML merged over the commented default case and validated (METHOD.md §9 cases).

``parse_case(path_or_mapping) -> Case``; every bad key or value raises :class:`CaseError` with one
line naming the key path, the value and what is allowed. ``default_case.yaml`` documents every key.
"""

from sph2mpi.case.model import (DEFAULT_CASE_TEXT, Case, CaseError, FluidRegion, Gauge,
                                dotted_overrides, load_yaml, parse_case)

__all__ = ["DEFAULT_CASE_TEXT", "Case", "CaseError", "FluidRegion", "Gauge", "dotted_overrides",
           "load_yaml", "parse_case"]
