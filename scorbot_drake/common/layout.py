"""Named segments of a packed vector: the one definition every port, log and kernel reads.

    READING = Layout(("lambda", 1), ("F_E", 6), ("wrench_D_W", 6))
    READING.size                -> 13
    READING["F_E"]              -> slice(1, 7)
    READING.start("F_E")        -> 1 (an int, for a compiled kernel's offsets)
    READING.split(v)            -> {"lambda": v[0:1], "F_E": v[1:7], "wrench_D_W": v[7:13]}
    READING.pack(lambda=..., F_E=..., wrench_D_W=...) -> the packed vector
    for name, size in READING   -> the fields in order (what a logger or a splitter walks)

Drake's `namedview` names scalar entries; a Layout names vector segments.
"""

from __future__ import annotations

import numpy as np


class Layout:
    """An ordered set of (name, size) segments of one packed vector."""

    def __init__(self, *fields: tuple[str, int]):
        self._fields = tuple((str(name), int(size)) for name, size in fields)
        self._slices: dict[str, slice] = {}
        start = 0
        for name, size in self._fields:
            if name in self._slices:
                raise ValueError(f"layout field '{name}' appears twice")
            if size < 1:
                raise ValueError(f"layout field '{name}' has size {size}: allowed >= 1")
            self._slices[name] = slice(start, start + size)
            start += size
        self.size = start

    def __iter__(self):
        return iter(self._fields)

    def __len__(self) -> int:
        return len(self._fields)

    def __contains__(self, name) -> bool:
        return name in self._slices

    def __getitem__(self, name: str) -> slice:
        try:
            return self._slices[name]
        except KeyError:
            raise KeyError(f"no field '{name}' in the layout: allowed {', '.join(self.names)}") from None

    def __repr__(self) -> str:
        return "Layout(" + ", ".join(f"{name}={size}" for name, size in self._fields) + ")"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self._fields)

    def start(self, name: str) -> int:
        return self[name].start

    def size_of(self, name: str) -> int:
        s = self[name]
        return s.stop - s.start

    def split(self, vector) -> dict[str, np.ndarray]:
        """Each field's entries of a packed vector (views; along the last axis for a 2-D log)."""
        vector = np.asarray(vector)
        if vector.shape[-1] != self.size:
            raise ValueError(f"a vector of {vector.shape[-1]} entries for a layout of {self.size}")
        return {name: vector[..., s] for name, s in self._slices.items()}

    def pack(self, **parts) -> np.ndarray:
        """The packed vector of every field given by name (each a number or an array)."""
        out = np.empty(self.size)
        try:
            if len(parts) != len(self._fields):
                raise KeyError
            for name, s in self._slices.items():
                out[s] = parts[name]
        except KeyError:
            missing = [name for name in self.names if name not in parts]
            extra = [name for name in parts if name not in self._slices]
            raise ValueError(f"pack: missing {missing}, unknown {extra}") from None
        return out

    def subset(self, *names: str) -> "Layout":
        """A layout of some of these fields, in the given order."""
        return Layout(*((name, self.size_of(name)) for name in names))
