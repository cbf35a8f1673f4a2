"""The object model: joints, OKSMs, and their JSON and Arrow forms."""

from pipeline.oksm.errors import OKSMValidationError
from pipeline.oksm.joint import Joint, JointType
from pipeline.oksm.model import OKSM, SOURCES
from pipeline.oksm.serialize import (
    load_json,
    oksm_from_dict,
    oksm_to_dict,
    oksms_from_arrow,
    oksms_to_arrow,
    save_json,
)

__all__ = [
    "OKSM",
    "SOURCES",
    "Joint",
    "JointType",
    "OKSMValidationError",
    "load_json",
    "oksm_from_dict",
    "oksm_to_dict",
    "oksms_from_arrow",
    "oksms_to_arrow",
    "save_json",
]
