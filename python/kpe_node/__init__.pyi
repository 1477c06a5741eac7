"""Typed stubs of kpe_node's Python package (see docs/python.md)."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_ParamValue = Union[bool, int, float, str, Sequence[Union[bool, int, float, str]]]

class Encodings(TypedDict):
    """One row per encoded box (boxes the node drops are missing; `index` says which)."""

    index: npt.NDArray[np.uint32]
    regions: npt.NDArray[np.float64]  # (N, 4) x_min, y_min, x_max, y_max
    clipped: npt.NDArray[np.bool_]
    beyond_image: npt.NDArray[np.bool_]
    angles: npt.NDArray[np.float32]  # (N, 10)
    sparse: npt.NDArray[np.float32]  # (N, S)
    dense: npt.NDArray[np.float32]  # (N, C, H, W), or (N, H, W, C) with dense.layout: hwc
    crops: npt.NDArray[Any]  # (N, H, W, C) uint8, or uint16 for mono16; empty without crops
    tensors: npt.NDArray[np.float32]  # (N, C, H, W) with crops.format: tensor
    points_beyond_fold: int
    boxes_dropped: int

class Camera:
    def __init__(
        self,
        k: Sequence[float],
        d: Sequence[float],
        distortion_model: str,
        width: int,
        height: int,
    ) -> None: ...
    @staticmethod
    def from_camera_info(info: Mapping[str, Any]) -> "Camera": ...
    @staticmethod
    def from_yaml(path: _Path) -> "Camera": ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def distortion_model(self) -> str: ...

class Encoder:
    def __init__(
        self,
        params: Optional[Mapping[str, _ParamValue]] = None,
        params_file: Optional[_Path] = None,
    ) -> None: ...
    def parameter(self, name: str) -> str: ...
    def encode(
        self,
        camera: Camera,
        boxes: npt.NDArray[np.float64],
        box_format: Literal["xyxy", "cxcywh"] = "xyxy",
    ) -> Encodings: ...
    def dense_angles(
        self,
        camera: Camera,
        boxes: npt.NDArray[np.float64],
        box_format: Literal["xyxy", "cxcywh"] = "xyxy",
        pad_to: Optional[int] = None,
    ) -> dict[str, npt.NDArray[Any]]: ...
    def crops(
        self,
        camera: Camera,
        image: npt.NDArray[Any],
        boxes: npt.NDArray[np.float64],
        box_format: Literal["xyxy", "cxcywh"] = "xyxy",
        encoding: Optional[str] = None,
    ) -> Encodings: ...

# With the `compressed` feature (default): the node's JPEG / PNG decoder.
def decode_image(
    data: bytes, format: str = "jpeg", max_pixels: int = 64_000_000
) -> tuple[npt.NDArray[Any], str]: ...

# With the `replay` feature (MATURIN_PEP517_ARGS="--features replay" pip install ./python):
def replay(
    input: _Path,
    output: _Path,
    params: Optional[Mapping[str, _ParamValue]] = None,
    params_file: Optional[_Path] = None,
) -> dict[str, Any]: ...
def read_encodings(path: _Path, topic: str = "/kpe/encodings") -> list[dict[str, Any]]: ...
