"""A training job as the DVC stages run it: a typed params block, train, save model and card.

``run_jobs`` trains several models at once, each in its own process with a fixed number of
torch threads: on 2 cores three single-threaded trainings side by side finish sooner than the
same trainings one after another on both cores (``benchmarks/train_workers.py``), and a fixed
thread count gives the same weights on any machine (the sums' order follows the threads).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import nn

from pipeline.networks.architectures import build_model
from pipeline.training.distributed import ALONE, Ranks
from pipeline.training.loop import device, load_checkpoint, save_checkpoint, train
from pipeline.training.model_card import data_hashes, model_card, write_card
from pipeline.training.train_params import FinetuneParams, Recipe, TrainParams
from pipeline.workers import PROCESSES, ExecutorParams, fan_out

log = logging.getLogger(__name__)


def new_model(params: TrainParams, kind: str, frames: int) -> nn.Module:
    """A freshly initialised ``kind`` model as a ``train`` block describes it: the motion
    channels it reads (``motion_cues``, ``dense_cues``), ``direction_shrink``, ``encoder`` and ``dropout``."""
    return build_model(
        kind,
        frames,
        params.cues(kind),
        params.direction_shrink,
        params.encoder,
        params.dropout,
        params.dense_cues,
    )


def run(
    params: Recipe,
    kind: str,
    frames: int,
    init: str | None,
    output: Path,
    live_dir: Path,
    position: int = 0,
    ranks: Ranks = ALONE,
) -> None:
    """Train (from ``init``'s weights when given), save the checkpoint and its card; the
    progress bar goes on line ``position`` (one line per model trained at once). Over several
    ``ranks``, only the leader logs and saves."""
    from dvclive.live import Live
    from scmrepo.exceptions import SCMError

    config = params.train_config(kind)
    torch.manual_seed(config.seed)  # the initial weights too: two runs give the same model
    # A fine-tune keeps its init's cues, shrink, widths and dropout.
    if init is not None:
        model = load_checkpoint(init)[0]
    elif isinstance(params, TrainParams):
        model = new_model(params, kind, frames)
    else:
        raise ValueError("a model trained from scratch needs a train block (TrainParams)")
    replay = params.replay if isinstance(params, FinetuneParams) and params.replay_batch > 0 else None
    start = time.perf_counter()
    if not ranks.leader:
        train(model, config, params.data, params.data, None, output.name, position, ranks, replay)
        return
    try:
        live = Live(str(live_dir), dvcyaml=None, save_dvc_exp=False, report=None)
    except SCMError as error:  # dvclive reads the git revision, which an empty repository lacks
        raise RuntimeError(f"dvclive cannot log to {live_dir}: {error}; make a first git commit") from error
    with live:
        model, result = train(
            model, config, params.data, params.data, live, output.name, position, ranks, replay
        )
    result.update(
        seconds=time.perf_counter() - start,
        device=device(),
        ranks=ranks.world,
        parameters=sum(p.numel() for p in model.parameters()),
    )
    data = {"train": params.data, "init": init, "hashes": data_hashes(params.data)}
    if replay is not None:
        data.update(replay=replay, replay_hashes=data_hashes(replay))
    card = model_card(kind, asdict(params), data, result)
    save_checkpoint(model, kind, frames, output / "model.pt", card)
    write_card(output, card)
    log.info("%s: best val loss %.3f in %.0f s -> %s", kind, result["best_score"], result["seconds"], output)


@dataclass(frozen=True)
class TrainingJob:
    """One model to train from scratch, as ``run_jobs`` hands it to a worker."""

    params: TrainParams
    """The ``train`` params block."""
    kind: str
    """The model: pokenet, gru or screwnet."""
    frames: int
    """Frames per sequence (``render_sim.frames``)."""
    output: Path
    """Folder of the checkpoint and its card."""
    live_dir: Path
    """Folder of the dvclive curves."""
    position: int
    """Line of this job's progress bar."""


def training_jobs(params: TrainParams, kinds: Sequence[str], frames: int) -> list[TrainingJob]:
    """One job per model of ``kinds``: checkpoints to ``<output>/<kind>``, curves to
    ``<live>/<kind>``, a progress-bar line each."""
    output, live = Path(params.output), Path(params.live)
    return [
        TrainingJob(params, kind, frames, output / kind, live / kind, position)
        for position, kind in enumerate(kinds)
    ]


def set_threads(threads: int) -> None:
    """Torch's threads in this process (0 leaves torch's default, one per core), and logging
    as the stages set it (a spawned worker starts without it)."""
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    if threads > 0:
        torch.set_num_threads(threads)


def _run_job(job: TrainingJob) -> str:
    run(job.params, job.kind, job.frames, None, job.output, job.live_dir, job.position)
    return job.kind


def run_jobs(
    jobs: Sequence[TrainingJob], workers: int, threads: int, executor: ExecutorParams = PROCESSES
) -> None:
    """Train every job, ``workers`` at a time in spawned processes (in this one when
    ``workers`` is 1), each with ``threads`` torch threads. The weights do not depend on
    ``workers``: each job seeds itself and the thread count is fixed."""
    for kind in fan_out(_run_job, jobs, workers, set_threads, (threads,), executor):
        log.info("%s: trained", kind)
