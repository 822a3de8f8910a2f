"""``import_ssp``: an SSP as an editable YAML diagram, its FMUs unpacked beside it
(``DIAGRAM.yaml`` and ``DIAGRAM_fmus/<the archive's paths>``, the blocks' paths relative).
Both places are checked writable, and the SSP checked whole, before anything is written."""
from __future__ import annotations

from pathlib import Path

import yaml

from cosim.output.folder import check_writable_file, check_writable_folder, write_atomic
from cosim.ssp.description import read_ssp


def fmu_folder(yaml_path: Path) -> Path:
    """Where import-ssp unpacks the FMUs of ``yaml_path``: ``<stem>_fmus`` beside it."""
    return yaml_path.with_name(f"{yaml_path.stem}_fmus")


def import_ssp(ssp: str | Path, out: str | Path, coupling: str | None = None) -> dict:
    """Write the SSP ``ssp`` as the YAML diagram ``out``; return its description."""
    out = Path(out)
    check_writable_file(out)
    check_writable_folder(fmu_folder(out), what=f"-o {out}: the FMU folder")
    data = read_ssp(ssp, coupling=coupling, fmu_root=fmu_folder(out),
                    relative_to=out.parent if str(out.parent) else Path("."))
    header = (f"# {out.name}: imported by cosim import-ssp from {Path(ssp).name}; the FMUs "
              f"are in {fmu_folder(out).name}/\n")
    text = header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    write_atomic(out, lambda path: path.write_text(text, encoding="utf-8"))
    return data
