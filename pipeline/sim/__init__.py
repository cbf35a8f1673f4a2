"""Simulated demonstrations: objects (procedural and PartNet-Mobility), demonstrations, cameras,
rendering (SAPIEN or Open3D), labels, and the sharded dataset they make."""
