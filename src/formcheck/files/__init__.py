"""Files: images, camera files, design files, JSON, and safe writing (an edge of the system: the
core never touches the file system).

Writes are atomic (a temporary file renamed into place), never overwrite an input, and refuse to
replace an existing file unless ``force`` is set.
"""

from .camera_file import camera_to_yaml_text, read_camera, write_camera
from .inputs import ImageReading, read_design, read_image, read_image_hashed, read_json, read_pallet, sha256_file
from .outputs import (
    IMAGE_EXTENSIONS,
    Terminated,
    check_output,
    check_outputs_distinct,
    image_bytes,
    json_bytes,
    write_bytes,
    write_files,
    write_image,
    write_json,
    write_text,
)

__all__ = [
    "read_image",
    "read_image_hashed",
    "ImageReading",
    "read_camera",
    "write_camera",
    "camera_to_yaml_text",
    "read_design",
    "read_pallet",
    "read_json",
    "write_json",
    "write_image",
    "sha256_file",
    "check_output",
    "check_outputs_distinct",
    "write_text",
    "write_bytes",
    "write_files",
    "image_bytes",
    "json_bytes",
    "IMAGE_EXTENSIONS",
    "Terminated",
]
