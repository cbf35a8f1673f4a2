"""The paper's metrics: per-joint errors, per-sample correctness, means with 95% CIs."""

from pipeline.evaluation.metrics import (
    JointComparison,
    SampleComparison,
    compare,
    direction_error_deg,
    position_error_cm,
    state_error,
)
from pipeline.evaluation.paired import paired_errors, paired_summary, summarize_pairs
from pipeline.evaluation.summary import mean_ci, proportion_ci, summarize, write_metrics

__all__ = [
    "JointComparison",
    "SampleComparison",
    "compare",
    "direction_error_deg",
    "mean_ci",
    "paired_errors",
    "paired_summary",
    "position_error_cm",
    "proportion_ci",
    "state_error",
    "summarize",
    "summarize_pairs",
    "write_metrics",
]
