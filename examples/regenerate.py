"""Execute the example notebooks in place, storing their outputs (figures included).

    python examples/regenerate.py            # every notebook in examples/
    python examples/regenerate.py slicing_a_study.ipynb

The kernel imports the package of this checkout (its root is put first on
``PYTHONPATH``), runs in ``examples/`` (where the notebooks find their study files)
and uses the ``python3`` kernel of the environment running this script.
"""

from __future__ import annotations

import os
import pathlib
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parent
ROOT = EXAMPLES.parent


def execute(path: pathlib.Path, *, timeout: int = 900):
    """Run the notebook at ``path`` top to bottom; return it with its outputs."""
    import nbformat
    from nbclient import NotebookClient

    os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    nb = nbformat.read(path, as_version=4)
    NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}).execute()
    return nb


def main(names: list[str]) -> int:
    import nbformat

    paths = [EXAMPLES / n for n in names] if names else sorted(EXAMPLES.glob("*.ipynb"))
    for path in paths:
        nbformat.write(execute(path), path)
        print(f"executed {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
