"""Learning sequential kinematic models (OKSMs) of articulated objects from demonstrations.

Rooms: ``oksm`` (the object model), ``geometry`` (lines, axes, rigid transforms),
``fitting`` (joint fitting by model selection), ``evaluation`` (the paper's metrics),
``shards`` (versioned Parquet shard store).
"""

from importlib.metadata import PackageNotFoundError, version

from pipeline.models.kernels import pin_cpu_kernels

pin_cpu_kernels()  # before torch's first operation anywhere: the same weights on any x86-64 machine

try:
    __version__ = version("oksm-pipeline")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
