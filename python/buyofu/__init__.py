"""buyofu: a motion-capture database searched with words.

Open a database, import takes, train, search; hits carry their fields as
attributes and give their frames as numpy arrays::

    import buyofu
    db = buyofu.open("library.db")          # created by the first import
    db.import_takes(["takes/"], collection="studio", dataset="bandai")
    db.train()
    hits = db.search("kick left", top=10)
    xyz = hits[0].frames()                  # frames x 20 points x 3, metres, y up
    hits[0].export("kick.bvh")

Every long call (import, train, segment, search) releases the GIL and takes an
optional ``progress(done, total)`` callback where the work has steps.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import BuyofuError, FormatError, StoreError

__all__ = [
    "open",
    "demo",
    "Database",
    "Hit",
    "Hits",
    "Take",
    "BuyofuError",
    "FormatError",
    "StoreError",
]

PathLike = Union[str, "os.PathLike[str]"]
Progress = Optional[Callable[[int, int], Any]]


def open(path: PathLike) -> "Database":  # noqa: A001 - the package's entry point
    """The database at ``path`` (a new file is created by the first import)."""
    return Database(path)


@dataclass(frozen=True)
class Take:
    """A stored take: where it came from and how it was read."""

    id: int
    path: str
    stem: str
    collection: str
    performer: Optional[str]
    fps: float
    frames: int
    raw: Dict[str, Any] = field(repr=False, compare=False)

    @staticmethod
    def _of(t: Dict[str, Any]) -> "Take":
        return Take(
            id=t.get("id"),
            path=t.get("source_path", t.get("path", "")),
            stem=t.get("stem", ""),
            collection=t.get("collection", ""),
            performer=t.get("performer"),
            fps=float(t.get("fps", 0.0)),
            frames=int(t.get("n_frames", t.get("frames", 0)) or 0),
            raw=t,
        )


class Hit:
    """One ranked motion. Its fields are the ``search --json`` hit's, as attributes:
    ``rank, motion, take, take_path, collection, performer, start_frame,
    end_frame, part, name, source, label, take_stem, seconds, score, strength,
    tier, candidate`` (and ``explain`` when asked for); the take's id is
    ``take_id``, since ``take()`` returns the take."""

    __slots__ = ("_db", "_raw")

    def __init__(self, db: "Database", raw: Dict[str, Any]):
        self._db = db
        self._raw = raw

    def __getattr__(self, name: str) -> Any:
        try:
            return self._raw[name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self) -> str:
        strength = self._raw.get("strength")
        shown = f"match {strength:.0f}" if strength is not None else f"score {self.score:.3g}"
        return (
            f"Hit(#{self.rank} motion {self.motion} {self.label!r} in {self.collection}/"
            f"{self.take_stem} frames {self.start_frame}-{self.end_frame}, {shown})"
        )

    @property
    def take_id(self) -> int:
        """The id of the take the motion lies in (the JSON's ``take``;
        :meth:`take` gives the take itself)."""
        return self._raw["take"]

    def to_dict(self) -> Dict[str, Any]:
        """The hit as the JSON contract's object."""
        return dict(self._raw)

    def frames(self) -> np.ndarray:
        """The motion's frames on the standard body: ``frames x points x 3``
        float32, metres, y up (point names: :meth:`Database.point_names`)."""
        return self._db.frames(self.motion)

    def take(self) -> Take:
        """The take the motion lies in."""
        return self._db.take_of(self.motion)

    def export(self, path: PathLike, from_source: bool = False, overwrite: bool = False) -> Dict[str, Any]:
        """Writes the motion as a BVH clip (see :meth:`Database.export`)."""
        return self._db.export(self.motion, path, from_source=from_source, overwrite=overwrite)


class Hits(Sequence[Hit]):
    """A query's hits, best first, with what the query became (``words``,
    ``classes``, ``corrections``, ``suggestions``, ``related``,
    ``matched_names``, ``unknown_words``, ``took_ms``...) as attributes."""

    def __init__(self, db: "Database", out: Dict[str, Any]):
        self._out = out
        self._hits = [Hit(db, h) for h in out.get("hits", [])]

    def __getitem__(self, i):  # type: ignore[override]
        return self._hits[i]

    def __len__(self) -> int:
        return len(self._hits)

    def __iter__(self) -> Iterator[Hit]:
        return iter(self._hits)

    def __getattr__(self, name: str) -> Any:
        try:
            return self._out[name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self) -> str:
        return f"Hits({len(self)} for {self._out.get('query')!r})"

    def to_json(self) -> Dict[str, Any]:
        """The whole answer as the ``search --json`` object."""
        return dict(self._out)

    def to_pandas(self):
        """The hits as a pandas DataFrame, one row a hit (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Hits.to_pandas needs pandas: pip install pandas") from e
        rows = []
        for h in self._hits:
            r = h.to_dict()
            r.pop("explain", None)
            c = r.pop("candidate", None)
            r["candidate"] = c["motion"] if c else None
            rows.append(r)
        return pd.DataFrame(rows)


class Database:
    """A buyofu database file. Each call opens it in the mode it needs: the first
    import creates it, ``train`` and ``segment`` write, the rest only read."""

    def __init__(self, path: PathLike):
        self._native = _native.Database(os.fspath(path))

    @property
    def path(self) -> str:
        return str(self._native.path)

    def __repr__(self) -> str:
        return f"buyofu.Database({self.path!r})"

    def import_takes(
        self,
        paths: Union[PathLike, Sequence[PathLike]],
        collection: Optional[str] = None,
        labels: Union[None, PathLike, Sequence[PathLike]] = None,
        dataset: Optional[str] = None,
        performer: Optional[str] = None,
        skeleton: Optional[PathLike] = None,
        skip_bad: bool = False,
        skip_existing: bool = False,
        progress: Progress = None,
    ) -> Dict[str, Any]:
        """Imports files or folders (recursive) as one transaction; a bad file
        raises :class:`FormatError` and nothing is imported (``skip_bad``: the
        readable ones are). ``skip_existing`` leaves out files already in the
        collection, so a folder can be imported again after files were added.
        A trained database indexes the new motions at once."""
        return json.loads(
            self._native.import_takes(
                _paths(paths),
                collection=collection,
                labels=None if labels is None else _paths(labels),
                dataset=dataset,
                performer=performer,
                skeleton=None if skeleton is None else os.fspath(skeleton),
                skip_bad=skip_bad,
                skip_existing=skip_existing,
                progress=progress,
            )
        )

    def train(
        self,
        collections: Optional[Sequence[str]] = None,
        parts: Optional[Sequence[str]] = None,
        progress: Progress = None,
    ) -> Dict[str, Any]:
        """Learns the word-pair subspaces from the labelled motions and indexes every motion."""
        return json.loads(
            self._native.train(
                collections=_list(collections), parts=_list(parts), progress=progress
            )
        )

    def segment(self, collections: Optional[Sequence[str]] = None, progress: Progress = None) -> Dict[str, Any]:
        """Cuts long takes into candidate basic motions and indexes them."""
        return json.loads(self._native.segment(collections=_list(collections), progress=progress))

    def search(
        self,
        query: str,
        top: int = 10,
        source: Optional[str] = None,
        part: Optional[str] = None,
        collections: Union[None, str, Sequence[str]] = None,
        explain: bool = False,
    ) -> Hits:
        """Motions for a word query, best first. ``source``: ``manual``, ``auto``
        or ``all`` (default); ``part``: ``whole`` (default), ``head``,
        ``right-arm``, ``left-arm``, ``chest``, ``legs``."""
        if not isinstance(query, str):
            raise ValueError("query: expected a string of words")
        out = self._native.search(
            query,
            top=_top(top),
            source=source,
            part=part,
            collections=_list(collections),
            explain=explain,
        )
        return Hits(self, json.loads(out))

    def like(
        self,
        example: Union[int, PathLike],
        top: int = 10,
        source: Optional[str] = None,
        part: Optional[str] = None,
        collections: Union[None, str, Sequence[str]] = None,
        skeleton: Optional[PathLike] = None,
        frames: Optional[tuple] = None,
    ) -> Hits:
        """Motions most like a stored motion (its id) or a BVH/AMC file
        (``frames=(first, last)``; an AMC file's ASF as ``skeleton``)."""
        if isinstance(example, bool):
            raise ValueError("like: expected a motion id or a file path")
        if isinstance(example, (int, np.integer)):
            out = self._native.like(
                motion=int(example), top=_top(top), source=source, part=part,
                collections=_list(collections),
            )
        else:
            out = self._native.like(
                path=os.fspath(example),
                skeleton=None if skeleton is None else os.fspath(skeleton),
                frames=None if frames is None else (int(frames[0]), int(frames[1])),
                top=_top(top), source=source, part=part, collections=_list(collections),
            )
        return Hits(self, json.loads(out))

    def motions(
        self,
        collections: Union[None, str, Sequence[str]] = None,
        name: Optional[str] = None,
        take: Optional[int] = None,
        auto: bool = False,
    ) -> List[Dict[str, Any]]:
        """The stored motions (the ``motions --json`` rows): labelled ones and
        takes, with ``auto=True`` also the candidates."""
        return json.loads(
            self._native.motions(collections=_list(collections), name=name, take=take, auto=auto)
        )

    def words(self, part: Optional[str] = None) -> Dict[str, Any]:
        """The words, word pairs and synonyms the trained model knows."""
        return json.loads(self._native.words(part=part))

    def show(self, motion: int) -> Dict[str, Any]:
        """A motion with its take (the ``show --json`` object)."""
        return json.loads(self._native.show(int(motion)))

    def take_of(self, motion: int) -> Take:
        """The take motion ``motion`` lies in."""
        return Take._of(self.show(motion)["take"])

    def frames(self, motion: int) -> np.ndarray:
        """Motion ``motion``'s frames on the standard body: ``frames x points x 3``
        float32, metres, y up."""
        data, n, points, _fps = self._native.frames(int(motion))
        return np.frombuffer(data, dtype="<f4").reshape(n, len(points), 3).copy()

    def point_names(self, motion: int) -> List[str]:
        """The names of the standard body's points, in :meth:`frames` order."""
        return list(self._native.frames(int(motion))[2])

    def export(self, motion: int, path: PathLike, from_source: bool = False, overwrite: bool = False) -> Dict[str, Any]:
        """Writes motion ``motion`` as a BVH clip (the standard body, or with
        ``from_source`` the take's own skeleton); an existing file is kept
        unless ``overwrite``."""
        return json.loads(
            self._native.export(int(motion), os.fspath(path), from_source=from_source, overwrite=overwrite)
        )


def demo(directory: PathLike, seed: int = 1, progress: Progress = None) -> Database:
    """A trained, segmented demo database of buyofu's synthetic performers
    (karate-like motions) in ``directory`` (``buyofu-demo.db`` and ``data/``)."""
    import shutil

    directory = os.fspath(directory)
    data = os.path.join(directory, "data")
    path = os.path.join(directory, "buyofu-demo.db")
    for suffix in ("", "-wal", "-shm"):
        if os.path.exists(path + suffix):
            os.remove(path + suffix)
    shutil.rmtree(data, ignore_errors=True)
    os.makedirs(data, exist_ok=True)
    _native.synthesise(data, seed=seed)
    db = Database(path)
    db.import_takes([data], collection="demo", dataset="synth", progress=progress)
    db.train(progress=progress)
    db.segment(progress=progress)
    return db


def _paths(p: Union[PathLike, Sequence[PathLike]]) -> List[str]:
    if isinstance(p, (str, os.PathLike)):
        return [os.fspath(p)]
    return [os.fspath(x) for x in p]


def _list(v: Union[None, str, Sequence[str]]) -> Optional[List[str]]:
    if v is None:
        return None
    if isinstance(v, str):
        return [v]
    return list(v)


def _top(top: int) -> int:
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)):
        raise ValueError(f"top: expected an integer, got {top!r}")
    return int(top)
