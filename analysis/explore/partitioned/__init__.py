"""Exploration split over partitions: worker processes or a Ray cluster."""

from .core import ModelSpec, PartitionedResult, partitioned_state_space
from .ray_backend import distributed_state_space

__all__ = ["partitioned_state_space", "distributed_state_space", "ModelSpec", "PartitionedResult"]
