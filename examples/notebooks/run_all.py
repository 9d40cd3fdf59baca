"""Execute every notebook here in a fresh kernel (nbclient), from this folder, and fail
on the first error; the committed notebooks carry no outputs (checked too).

    python examples/notebooks/run_all.py
"""

import pathlib
import sys

import nbformat
from nbclient import NotebookClient

HERE = pathlib.Path(__file__).resolve().parent


def main():
    notebooks = sorted(HERE.glob("*.ipynb"))
    if not notebooks:
        sys.exit("no notebooks found")
    for path in notebooks:
        nb = nbformat.read(path, as_version=4)
        # A notebook on data that lives beside the checkout (never copied into it) is
        # skipped, saying so, on a machine without that data.
        needs = nb.metadata.get("flexlink", {}).get("needs")
        if needs and not (HERE.parents[1] / needs).exists():
            print(f"{path.name}: skipped ({needs} is not beside the checkout)")
            continue
        for cell in nb.cells:
            if cell.cell_type == "code" and (cell.outputs or cell.execution_count):
                sys.exit(f"{path.name}: committed with outputs (strip them)")
        NotebookClient(nb, timeout=600, kernel_name="python3",
                       resources={"metadata": {"path": str(HERE)}}).execute()
        print(f"{path.name}: {sum(c.cell_type == 'code' for c in nb.cells)} cells ran")


if __name__ == "__main__":
    main()
