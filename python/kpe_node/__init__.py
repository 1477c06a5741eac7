"""kpe_node: intrinsics-aware positional encodings (KPE) of image crops.

The encoder kpe_node's ROS 2 node runs, for training code: `Camera` is a calibration checked
as the node checks one, `Encoder` takes the node's parameter names, and `encode` / `crops`
run the node's own pipeline on one frame. See docs/python.md.
"""

from ._kpe_node import Camera, Encoder, __version__

__all__ = ["Camera", "Encoder", "__version__"]
