"""Type stubs of the native module (see the docstrings: help(fogbench.fog) and the rest)."""

from os import PathLike
from typing import Any, Iterator, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ImageArray = Union[npt.NDArray[np.uint8], npt.NDArray[np.uint16], npt.NDArray[np.float32]]
FloatMap = Union[npt.NDArray[np.float32], npt.NDArray[np.float64]]
MaskArray = Union[npt.NDArray[np.bool_], npt.NDArray[np.integer[Any]]]
Airlight = Union[float, Tuple[float, float, float]]
Calibration = dict[str, Any]
Report = dict[str, Any]

def imagenet_c_fog(image: ImageArray, severity: int, seed: int = 0) -> ImageArray:
    """ImageNet-C fog, byte for byte ``np.random.seed(seed); imagecorruptions.corrupt(image,
    corruption_name='fog', severity=severity)``: uint8 H×W or H×W×3 in, uint8 H×W×3 out."""
    ...

def fog(
    left: ImageArray,
    right: ImageArray,
    disp_left: FloatMap,
    disp_right: Optional[FloatMap] = None,
    *,
    focal: float,
    baseline: float,
    doffs: float = 0.0,
    principal: Optional[Tuple[float, float]] = None,
    beta: Optional[float] = None,
    visibility: Optional[float] = None,
    airlight: Optional[Airlight] = None,
    sky: str = "infinite",
    linear: bool = False,
    distance: Literal["planar", "ray"] = "planar",
    guided: Optional[Union[Tuple[int, float], str]] = None,
    profile: Optional[str] = None,
    seed: int = 0,
    return_transmission: bool = False,
) -> Tuple[np.ndarray, ...]: ...

class FogSampler:
    def __init__(
        self,
        preset: Optional[str] = None,
        *,
        beta: Optional[Union[float, str, Tuple[float, float]]] = None,
        visibility: Optional[Union[float, str, Tuple[float, float]]] = None,
        airlight: Optional[Union[float, str, Tuple[float, float], Tuple[float, float, float]]] = None,
        calibration: Optional[Literal["preset", "dataset"]] = None,
        focal: Optional[float] = None,
        baseline: Optional[float] = None,
        sky: Optional[str] = None,
        linear: bool = False,
        distance: Optional[Literal["planar", "ray"]] = None,
        guided: Optional[Union[Tuple[int, float], str]] = None,
        profile: Optional[str] = None,
        seed: int = 0,
    ) -> None: ...
    def params(self, sample_id: str) -> dict[str, Any]: ...
    @property
    def fixed_calibration(self) -> Optional[Tuple[float, float]]: ...
    def __call__(
        self,
        sample_id: str,
        left: ImageArray,
        right: ImageArray,
        disp_left: FloatMap,
        disp_right: Optional[FloatMap] = None,
        calibration: Optional[Calibration] = None,
        *,
        return_transmission: bool = False,
    ) -> Tuple[np.ndarray, ...]: ...

def evaluate(
    pred: FloatMap,
    gt: Union[FloatMap, dict[str, Any]],
    protocol: str = "all",
    *,
    gt_noc: Optional[FloatMap] = None,
    noc_mask: Optional[MaskArray] = None,
    all_mask: Optional[MaskArray] = None,
    foreground: Optional[MaskArray] = None,
    calibration: Optional[Calibration] = None,
    depth_gt: Optional[FloatMap] = None,
    pred_is_depth: bool = False,
    id: Optional[str] = None,
) -> Report: ...
def protocols() -> list[str]: ...

class Accumulator:
    def __init__(self, protocol: str = "all") -> None: ...
    def add(
        self,
        pred: FloatMap,
        gt: Union[FloatMap, dict[str, Any]],
        *,
        gt_noc: Optional[FloatMap] = None,
        noc_mask: Optional[MaskArray] = None,
        all_mask: Optional[MaskArray] = None,
        foreground: Optional[MaskArray] = None,
        calibration: Optional[Calibration] = None,
        depth_gt: Optional[FloatMap] = None,
        pred_is_depth: bool = False,
        id: Optional[str] = None,
    ) -> dict[str, float]: ...
    def result(self) -> Report: ...
    @property
    def protocol(self) -> str: ...
    def __len__(self) -> int: ...

class Dataset:
    @property
    def layout(self) -> str: ...
    @property
    def root(self) -> str: ...
    @property
    def ids(self) -> list[str]: ...
    def __len__(self) -> int: ...
    @overload
    def __getitem__(self, key: int) -> dict[str, Any]: ...
    @overload
    def __getitem__(self, key: str) -> dict[str, Any]: ...
    def __iter__(self) -> Iterator[dict[str, Any]]: ...
    def info(self) -> dict[str, Any]: ...

def open(
    root: Union[str, PathLike[str]],
    layout: Optional[str] = None,
    split: Optional[str] = None,
    *,
    pass_: Optional[str] = None,
) -> Dataset: ...

class Model:
    @property
    def name(self) -> str: ...
    @property
    def spec(self) -> str: ...
    @property
    def needs_clean_pair(self) -> bool: ...
    def predict(
        self,
        left: ImageArray,
        right: ImageArray,
        *,
        max_disp: Optional[int] = None,
        clean: Optional[Tuple[ImageArray, ImageArray]] = None,
        id: Optional[str] = None,
    ) -> npt.NDArray[np.float32]: ...

def load(spec: str) -> Model: ...
def names() -> list[Tuple[str, str]]: ...
def read_image(path: Union[str, PathLike[str]]) -> np.ndarray: ...
def read_disparity(
    path: Union[str, PathLike[str]], format: Optional[str] = None
) -> npt.NDArray[np.float32]: ...
