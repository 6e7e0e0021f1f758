"""Type stubs of dicycle._core, the compiled half of the package (python/src/lib.rs).
Call the functions of ``dicycle`` instead; these take the arguments it has shaped."""

from typing import Any, Callable, Optional

import numpy as np
import numpy.typing as npt

__version__: str

class DicycleError(Exception):
    """A failure while running valid input (the CLI's exit status 1)."""

# (file, text, sets): a scenario file or TOML text (or neither), then --set pairs.
Source = tuple[Optional[str], Optional[str], list[tuple[str, str]]]

def simulate(source: Source) -> tuple[list[tuple[str, str, npt.NDArray[np.float64]]], dict[str, Any], str]: ...
def sweep(
    file: Optional[str],
    text: Optional[str],
    sets: list[str],
    progress: Optional[Callable[[str, int, int, bool], Any]] = None,
) -> tuple[dict[str, Any], list[list[tuple[str, Any]]], list[str]]: ...
def ensemble(
    keys: list[str],
    params: npt.NDArray[np.float64],
    outcomes: list[str],
    source: Source,
    nan: bool,
) -> npt.NDArray[np.float64]: ...
def linearize(source: Source, numeric: bool) -> dict[str, Any]: ...
def design(source: Source) -> dict[str, Any]: ...
