"""DVC stage shard_real: recordings with their marker ground truth as ``sequence`` samples.

Reads params ``shard_real``, ``data/frames`` and ``data/groundtruth``; writes
``data/shards/real/{train,val,test}`` (source ``recording``, point labels -1: unknown), each
cloud cut as ``oksm predict`` cuts it (``groundtruth.samples``).
Sessions are split by a seeded shuffle in the given proportions. A session whose ground truth
left a part out as uncertain is no sample: its labels would miss that joint.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from pipeline.groundtruth.samples import recording_sample
from pipeline.groundtruth.scoring_params import ShardRealParams
from pipeline.oksm import oksm_from_dict
from pipeline.recordings.formats import RecordingError
from pipeline.shards.provenance import Provenance
from pipeline.shards.reader import open_dataset
from pipeline.shards.writer import DatasetWriter
from pipeline.splits import split_counts
from pipeline.stage import open_stage

log = logging.getLogger("shard_real")


def main() -> None:
    stage = open_stage("shard_real", __doc__)
    params = stage.typed(ShardRealParams)
    frames_root, truth_root = Path(params.frames), Path(params.groundtruth)
    results = [json.loads(p.read_text()) for p in sorted(truth_root.glob("*.json"))]
    usable = [r for r in results if "error" not in r and r["oksm"]["joints"] and not r.get("uncertain")]
    for result in results:
        if result.get("uncertain"):
            log.warning("%s: no sample, parts left uncertain: %s", result["session"], result["uncertain"])
    rng = np.random.default_rng(params.seed)
    splits = split_counts(len(usable), {str(k): v for k, v in params.split_ratios.items()})
    splits = [splits[i] for i in rng.permutation(len(usable))]
    dimensions = {"frames": params.frames_per_sample, "points": params.points}
    provenance = Provenance.collect(params=stage.params)
    with DatasetWriter(params.output, "sequence", dimensions, provenance) as writer:
        for result, split in zip(usable, splits, strict=True):
            root = frames_root / result["session"]
            dataset = open_dataset(root, "demo")
            depths, K = [], None
            for group in dataset.iter_arrays(["depth", "intrinsics"]):
                depths += [np.asarray(d[0], np.uint16) for d in group["depth"]]  # mm
                K = group["intrinsics"][0][0]
            assert K is not None
            try:
                row, chosen = recording_sample(
                    depths,
                    K,
                    oksm_from_dict(result["oksm"]),
                    dimensions["frames"],
                    dimensions["points"],
                    rng,
                    root,
                )
            except RecordingError as error:
                log.warning("%s: no sample: %s", result["session"], error)
                continue
            oksm = row["oksm"]
            row.update(
                sample_id=result["session"],
                object_id=result["session"],
                category=oksm["category"],
                source="recording",
                split=split,
                seed=-1,
            )
            writer.write_rows(split, [row])
            log.info("%s -> %s (%d joints, frames %s)", result["session"], split, row["dof"], chosen.tolist())


if __name__ == "__main__":
    main()
