"""Type stubs of the Rust extension (answers are JSON texts of the CLI's contracts)."""

from typing import Any, Callable, List, Optional, Tuple

class BuyofuError(Exception): ...

class FormatError(BuyofuError):
    file: Optional[str]
    line: Optional[int]
    column: Optional[int]

class StoreError(BuyofuError): ...

_Progress = Optional[Callable[[int, int], Any]]

class Database:
    def __init__(self, path: str) -> None: ...
    @property
    def path(self) -> str: ...
    def import_takes(
        self,
        paths: List[str],
        collection: Optional[str] = ...,
        labels: Optional[List[str]] = ...,
        dataset: Optional[str] = ...,
        performer: Optional[str] = ...,
        skeleton: Optional[str] = ...,
        skip_bad: bool = ...,
        skip_existing: bool = ...,
        progress: _Progress = ...,
    ) -> str: ...
    def train(
        self,
        collections: Optional[List[str]] = ...,
        parts: Optional[List[str]] = ...,
        progress: _Progress = ...,
    ) -> str: ...
    def segment(self, collections: Optional[List[str]] = ..., progress: _Progress = ...) -> str: ...
    def search(
        self,
        query: str,
        top: int = ...,
        source: Optional[str] = ...,
        part: Optional[str] = ...,
        collections: Optional[List[str]] = ...,
        explain: bool = ...,
    ) -> str: ...
    def like(
        self,
        motion: Optional[int] = ...,
        path: Optional[str] = ...,
        skeleton: Optional[str] = ...,
        frames: Optional[Tuple[int, int]] = ...,
        top: int = ...,
        source: Optional[str] = ...,
        part: Optional[str] = ...,
        collections: Optional[List[str]] = ...,
    ) -> str: ...
    def motions(
        self,
        collections: Optional[List[str]] = ...,
        name: Optional[str] = ...,
        take: Optional[int] = ...,
        auto: bool = ...,
    ) -> str: ...
    def words(self, part: Optional[str] = ...) -> str: ...
    def show(self, motion: int) -> str: ...
    def frames(self, motion: int) -> Tuple[bytes, int, List[str], float]: ...
    def export(self, motion: int, path: str, from_source: bool = ..., overwrite: bool = ...) -> str: ...

def synthesise(dir: str, seed: int = ...) -> int: ...
