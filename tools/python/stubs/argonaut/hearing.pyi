from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

class _pybind11_type(type): ...  # pybind11 classes' metaclass (pybind11_builtins)


_Signal = Union[npt.NDArray[np.float32], npt.NDArray[np.float64], Sequence[float], Sequence[Sequence[float]]]
_Vec3 = Union[Tuple[float, float, float], Tuple[float, float], Sequence[float]]
from .direction import ArrayGeometry, BearingEvent
from .phonemes import Frame, _ProfileLike

class Heard(metaclass=_pybind11_type):
    def __init__(self, *args: Any, **kwargs: Any) -> None: ...  # no constructor: raises TypeError
    @property
    def frame(self) -> Frame: ...
    @property
    def bearing(self) -> Optional[BearingEvent]: ...
    @property
    def for_us(self) -> bool: ...
    @property
    def located(self) -> bool: ...
    @property
    def partial(self) -> bool: ...
    @property
    def heard_s(self) -> float: ...

class HearingPipeline(metaclass=_pybind11_type):
    def __init__(self, profile: _ProfileLike, rate_hz: float, array: ArrayGeometry, address: int = ...,
                 locate: str = ..., estimator: str = ..., temperature_c: float = ...,
                 history_s: float = ..., receiver_channel: int = ...) -> None: ...
    def push(self, block: _Signal) -> List[Heard]: ...
    def flush(self) -> List[Heard]: ...
    @property
    def stream_end_frame(self) -> int: ...
    @property
    def channels(self) -> int: ...
