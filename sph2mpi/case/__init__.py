"""Case files: YAML merged over the default case and validated (METHOD.md §9 cases).

``parse_case(path_or_mapping) -> Case``; every bad key or value raises :class:`CaseError` with one
line naming the key path, the value and what is allowed. The schema (:mod:`sph2mpi.case.schema`)
defines every key once; :data:`DEFAULT_CASE_TEXT` (``--print-default-case``) is generated from it.
"""

from sph2mpi.case.errors import CaseError
from sph2mpi.case.loading import dotted_overrides, load_yaml, parse_case
from sph2mpi.case.schema import Case, FluidRegion, Gauge
from sph2mpi.case.default_text import default_case_text

#: the commented default case, generated from the schema (``python -m sph2mpi --print-default-case``)
DEFAULT_CASE_TEXT: str = default_case_text()

__all__ = ["DEFAULT_CASE_TEXT", "Case", "CaseError", "FluidRegion", "Gauge", "dotted_overrides",
           "load_yaml", "parse_case"]
