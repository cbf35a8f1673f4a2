"""The paper's metrics: per-joint errors, per-sample correctness, means with 95% CIs."""

from pipeline.scoring.comparison import (
    JointComparison,
    SampleComparison,
    compare,
    direction_error_deg,
    position_error_cm,
    state_error,
)
from pipeline.scoring.paired import paired_errors, paired_summary, summarize_pairs
from pipeline.scoring.summary import mean_ci, proportion_ci, summarize, write_metrics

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
