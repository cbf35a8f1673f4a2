"""Which Vulkan driver SAPIEN gets: the machine's, else the software one ``scripts/setup.sh``
unpacked into the checkout.

On a machine without a GPU driver the set-up script unpacks Mesa's lavapipe into
``.cache/mesa`` and exports ``VK_ICD_FILENAMES`` for the command it runs. A stage or ``oksm``
command run later from a shell that never got that variable found no device: simulation fell
back to Open3D and the recorder stopped. Every entry point that may render
(``pipeline.stage.open_stage``, the ``oksm`` command) calls ``use_checkout_vulkan`` first; a
value the user set, or a GPU driver on the machine, is kept.
"""

from __future__ import annotations

import os
from pathlib import Path

#: The ICD file ``scripts/setup.sh`` writes, relative to the checkout.
CHECKOUT_ICD = Path(".cache/mesa/lvp_icd.json")
#: Where the machine's Vulkan loader looks for drivers' ICD files.
SYSTEM_ICD_FOLDERS = (Path("/usr/share/vulkan/icd.d"), Path("/etc/vulkan/icd.d"))


def checkout_root() -> Path:
    """The checkout this package runs from (``pipeline/`` sits in it)."""
    return Path(__file__).resolve().parents[1]


def gpu_driver(folders: tuple[Path, ...] = SYSTEM_ICD_FOLDERS, dri: Path = Path("/dev/dri")) -> bool:
    """Whether the machine has a GPU's Vulkan driver: an NVIDIA ICD file, or a DRI render node
    (as ``scripts/setup.sh`` tells it)."""
    files = [p for folder in folders if folder.is_dir() for p in folder.iterdir()]
    nvidia = any("nvidia" in p.name.lower() for p in files)
    return nvidia or any(dri.glob("renderD*"))


def use_checkout_vulkan(root: Path | None = None) -> str | None:
    """Point ``VK_ICD_FILENAMES`` (and Mesa's shader cache) at the checkout's software driver
    when it is unset, the machine has no GPU driver and ``root``/``CHECKOUT_ICD`` exists; the
    ICD file used, or None when nothing was changed."""
    root = root or checkout_root()
    icd = root / CHECKOUT_ICD
    if os.environ.get("VK_ICD_FILENAMES") or not icd.is_file() or gpu_driver():
        return None
    os.environ["VK_ICD_FILENAMES"] = str(icd)
    os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(root / ".cache" / "mesa-shaders"))
    return str(icd)
