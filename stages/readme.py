"""DVC stage readme: the README's results section from the metrics of this run.

Reads params ``readme``; writes the axis-1 errors of every model on every test set
(``metrics/evaluate``), the featured model against each other one per category of a set
(``featured``, ``paired_set``), how far the estimated fronts are (``front.json``, where the
evaluate stage wrote one), the planning success (``metrics/plan.json``) and a sample picture
(copied to ``reports/sample.png``, which git keeps) between the README's results markers.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from pipeline.evaluation.readme_params import ReadmeParams
from pipeline.evaluation.readme_section import replace_section, results_section
from pipeline.io import atomic_path, atomic_write_text
from pipeline.stage import open_stage


def main() -> None:
    params = open_stage("readme", __doc__).typed(ReadmeParams)
    evaluated = {
        name: json.loads((Path(params.evaluate) / f"{name}.json").read_text()) for name in params.models
    }
    planned = json.loads(Path(params.plan).read_text())
    with atomic_path(params.picture) as temporary:
        shutil.copyfile(params.source_picture, temporary)
    paired_file = Path(params.evaluate) / f"paired_{params.featured}.json"
    paired = (json.loads(paired_file.read_text()), params.featured, params.paired_set)
    front_file = Path(params.evaluate) / "front.json"
    fronts = json.loads(front_file.read_text()) if front_file.is_file() else None
    section = results_section(evaluated, planned, list(params.sets), params.picture, paired, fronts)
    readme = Path(params.readme)
    atomic_write_text(readme, replace_section(readme.read_text(), section))


if __name__ == "__main__":
    main()
