"""Learning sequential kinematic models (OKSMs) of articulated objects from demonstrations.

Rooms: ``oksm`` (the object model), ``geometry`` (lines, axes, rigid transforms),
``fitting`` (joint fitting by model selection), ``evaluation`` (the paper's metrics),
``shards`` (versioned Parquet shard store). Importing it changes nothing: the entry points
that run torch pin its CPU kernels (``pipeline.kernels``).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("oksm-pipeline")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
