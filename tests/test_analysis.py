"""The analysis scripts' own building blocks (the scripts themselves are run by hand)."""

import numpy as np

from analysis.table6_readings import PRINTED_VALUES, readings
from hcobs.vehicles import preset


def test_table6_readings_cover_the_sign_choices_and_the_preset():
    rows = readings()
    labels = [label for label, _ in rows]
    assert len(set(labels)) == 9 and labels[-1] == "as printed"
    assert rows[-1][1] == PRINTED_VALUES
    t3, t6 = preset("table3"), preset("table6")
    signs = set()
    for _, values in rows[:-1]:
        # each reading moves cf, cr, kr off Table 3 by the relative errors printed in the
        # paper's Table 6 (8.1, 2.2 and 8.3 %)
        rel = {k: values[k] / getattr(t3, k) - 1 for k in ("cf", "cr", "kr")}
        np.testing.assert_allclose(np.abs(list(rel.values())), [0.081, 0.022, 0.083], rtol=1e-12)
        signs.add(tuple(np.sign(list(rel.values()))))
    assert len(signs) == 8
    # the preset is exactly one of the eight
    matches = [
        label
        for label, v in rows[:-1]
        if all(np.isclose(v[k], getattr(t6, k), rtol=1e-12) for k in v)
    ]
    assert matches == ["cf- cr- kr+"]
