"""The Python API reference, python/docs/api/, from the installed package's docstrings and stubs.

    python python/docs/build.py [OUT]        (default: python/docs/api)

Run it with the Python where ``pip install ./python pdoc`` was done. CI
(``.ci/run``) builds it into a temporary folder and fails when the
checked-in copy differs: a docstring changed without this being run.

pdoc orders a class's members by their source; the native module's classes
have none, and their properties come in an order that changes from one
process to the next, so those are put in name order. Pages show no source
and no pdoc version, so they are the same wherever the package is installed.
"""

import sys
from pathlib import Path

import pdoc
import pdoc.doc_ast

_by_source = pdoc.doc_ast.sort_by_source


def _sort_by_source(obj, sorted_members, unsorted_members):
    found, rest = _by_source(obj, sorted_members, unsorted_members)
    return found, dict(sorted(rest.items()))


pdoc.doc_ast.sort_by_source = _sort_by_source


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent / "api"
    pdoc.render.configure(show_source=False, search=False, footer_text="cgrail")
    pdoc.pdoc("cgrail", "cgrail.envs", "cgrail.open_ended", "cgrail.record", output_directory=out)


if __name__ == "__main__":
    main()
