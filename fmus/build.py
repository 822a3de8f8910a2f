"""Build the project's own FMUs from diagrams/figure2.yaml (the built files are not committed).

    .venv/bin/python fmus/build.py            # FMI 2.0 and 3.0, Co-Simulation + Model Exchange

writes fmus/actuator.fmu, fmus/arm.fmu, fmus/controller.fmu (FMI 2.0) and
fmus/actuator_fmi3.fmu, fmus/arm_fmi3.fmu, fmus/controller_fmi3.fmu (FMI 3.0). Each is one
`cosim export-fmu` call; the same commands work from a shell.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIAGRAM = HERE.parent / "diagrams" / "figure2.yaml"

#: FMU name -> the blocks of figure2.yaml it holds
GROUPS = {
    "actuator": ["actuator"],
    "arm": ["plant"],
    "controller": ["reference", "adaptive_law", "vsc", "estimator"],
}


def commands() -> list[list[str]]:
    """The `cosim export-fmu` argument lists the recipe runs."""
    result = []
    for fmi, suffix in (("2", ""), ("3", "_fmi3")):
        for name, blocks in GROUPS.items():
            args = ["export-fmu", str(DIAGRAM)]
            for block in blocks:
                args += ["--block", block]
            args += ["-o", str(HERE / f"{name}{suffix}.fmu"), "--fmi", fmi, "--interface", "both"]
            result.append(args)
    return result


def main() -> int:
    sys.path.insert(0, str(HERE.parent))
    from cosim.cli.main import main as cosim

    for args in commands():
        status = cosim(args)
        if status != 0:
            return status
    return 0


if __name__ == "__main__":
    sys.exit(main())
