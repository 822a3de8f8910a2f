"""docs/example.ipynb runs from top to bottom on today's code (nbclient), and shows what it
says: the drawn diagram, the results' HTML view, the plots, the sweep of phi."""
from __future__ import annotations

import nbformat
import pytest
from nbclient import NotebookClient


@pytest.mark.slow
def test_the_example_notebook_runs_and_shows_its_pictures(repo_root):
    path = repo_root / "docs" / "example.ipynb"
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    html = [o.data["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert html[0].startswith("<svg") and "block-plant" in html[0]        # the diagram
    assert "<b>Results</b>: ok" in html[1] and "rad/s" in html[1]         # the results
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 2     # the two plots
    printed = "".join(o.text for o in outputs if o.output_type == "stream")
    assert printed.count(": ok, max error after 5 s") == 6                 # the sweep
