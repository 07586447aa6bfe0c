"""The trace columns have one source, the Rust sample schema (`ahpf_sim::trace`): `ahpf.trace`
reads their names, shapes and descriptions from the native module at import, and the typed
column attributes of `ahpf.trace.Trace` (what type checkers see) are checked here against it."""

from __future__ import annotations

import numpy as np

from ahpf import _ahpf
from ahpf.trace import COLUMNS, DESCRIPTIONS, Trace


def test_columns_and_descriptions_are_the_native_modules():
    assert list(COLUMNS.items()) == [(n, tuple(s)) for n, s in _ahpf.TRACE_COLUMNS]
    assert list(DESCRIPTIONS.items()) == list(_ahpf.TRACE_DESCRIPTIONS)
    # The descriptions are the Rust fields' doc comments.
    assert DESCRIPTIONS["t_s"] == "Time, s."
    assert DESCRIPTIONS["theta_d"] == "`θ̂_d`, arm 1 then arm 2."


def test_the_typed_trace_attributes_are_exactly_the_columns_in_order():
    typed = [k for k, v in Trace.__annotations__.items() if v in ("np.ndarray", np.ndarray)]
    assert typed == list(COLUMNS)


def test_a_recorded_trace_has_every_column_with_its_shape():
    tr = _ahpf.Simulation("S2", "ahpf", gains="paper", duration_s=0.005).run()
    for name, shape in COLUMNS.items():
        a = getattr(tr, name)
        assert a.shape == (len(tr),) + shape, name
        assert a.dtype == (bool if name == "in_contact" else np.float64), name
