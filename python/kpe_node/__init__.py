"""kpe_node: intrinsics-aware positional encodings (KPE) of image crops.

The encoder kpe_node's ROS 2 node runs, for training code: `Camera` is a calibration checked
as the node checks one, `Encoder` takes the node's parameter names, and `encode` / `crops`
run the node's own pipeline on one frame. Built with the `replay` feature, `replay` and
`read_encodings` run `kpe_node replay`'s own code on whole logs. See docs/python.md.
"""

from . import _kpe_node
from ._kpe_node import Camera, Encoder, __version__

__all__ = ["Camera", "Encoder", "__version__"]

if hasattr(_kpe_node, "decode_image"):
    from ._kpe_node import decode_image

    __all__ += ["decode_image"]

if hasattr(_kpe_node, "replay"):
    from ._kpe_node import read_encodings, replay

    __all__ += ["replay", "read_encodings"]
