"""Sphinx configuration of the prefenvs reference documentation (``make docs``)."""

import sys
import warnings
from pathlib import Path

# sphinx-autodoc-typehints still calls a parser API that Sphinx 9 deprecates (once per
# docstring: 100+ lines of noise); it works until Sphinx 10, which its next release supports
warnings.filterwarnings("ignore", message=r".*set_application' is deprecated",
                        module="sphinx_autodoc_typehints")
warnings.filterwarnings("ignore", message=r".*set_application' is deprecated")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))

project = "prefenvs"
author = "prefenvs contributors"
copyright = "prefenvs contributors"  # noqa: A001  (Sphinx's name)
release = "0.1.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx_autodoc_typehints",
    "sphinxcontrib.autodoc_pydantic",
    "sphinxarg.ext",
    "prefenvs_pages",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "images/README*", "results/**"]  # results/: data behind results.md
html_theme = "furo"
html_title = "prefenvs"
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_mock_imports: list[str] = []
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_attr_annotations = True
typehints_fully_qualified = False
always_document_param_types = False

autodoc_pydantic_model_show_json = False
autodoc_pydantic_model_show_config_summary = False
autodoc_pydantic_model_show_validator_summary = False
autodoc_pydantic_model_show_validator_members = False
autodoc_pydantic_model_show_field_summary = True
autodoc_pydantic_field_list_validators = False
autodoc_pydantic_model_member_order = "bysource"

# Forward references under ``from __future__ import annotations`` that name TYPE_CHECKING-only
# imports, and the same class exported from two modules, are not errors of the docs.
suppress_warnings = [
    "sphinx_autodoc_typehints.forward_reference",
    "sphinx_autodoc_typehints.guarded_import",
    "ref.python",
    "myst.xref_missing",
]
