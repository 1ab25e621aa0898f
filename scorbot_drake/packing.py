"""One Python callback, many ports: a packed vector output split into named diagram outputs.

A system that computes several signals at once (the F/T sensor's reading, the reference's
sample) gives them as one packed vector port, and `export_split` exports each signal as an
output of the enclosing diagram, selected by one of Drake's MatrixGains (C++). A MatrixGain's
output depends on its input alone; a Demultiplexer would split the vector too, but its outputs
depend on time as well, so every advance of the clock would invalidate whatever reads them
(the controller's inputs-only cache entry, computed twice per plant step instead of once).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import MatrixGain


def export_split(builder, packed_port, layout) -> None:
    """For each (name, size) of layout, in the order of packed_port's entries, adds a MatrixGain
    named `name` that selects those entries and exports its output as `name`."""
    total = sum(size for _, size in layout)
    if packed_port.size() != total:
        raise ValueError(f"port '{packed_port.get_name()}' has {packed_port.size()} entries, the layout {total}")
    start = 0
    for name, size in layout:
        select = np.zeros((size, total))
        select[:, start : start + size] = np.eye(size)
        gain = builder.AddNamedSystem(name, MatrixGain(select))
        builder.Connect(packed_port, gain.get_input_port())
        builder.ExportOutput(gain.get_output_port(), name)
        start += size
