#!/usr/bin/env python3
"""The 13 four-quadrant B-series sets against the B-series polynomials in the first quadrant.

    PYTHONPATH=. .venv/bin/python benchmarks/series_agreement.py

Per set: K_T(0), K_Q(0) of the four-quadrant set (M10) and of the polynomials (Oosterveld & van
Oossanen 1975), their relative difference at J = 0, and the largest |difference| of K_T and of
K_Q over J in [0, 0.8 J_0] (J_0 the polynomials' zero-thrust J), relative to the polynomials'
value at J = 0.  Arithmetic only: the figures do not depend on the machine.
"""

from __future__ import annotations

import numpy as np

from thrust_estimator.core.propeller import wageningen
from thrust_estimator.core.series import four_quadrant_set, parse_series, polynomial_curve
from thrust_estimator.core.wageningen_4q import FOUR_QUADRANT_SETS


def main() -> None:
    print(
        "| set | P/D | K_T(0) 4Q | K_T(0) poly | dK_T(0) | K_Q(0) 4Q | K_Q(0) poly | dK_Q(0)"
        " | max dK_T | max dK_Q |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, pitch in sorted(FOUR_QUADRANT_SETS, key=lambda k: (parse_series(k[0]), k[1])):
        z, area = parse_series(name)
        j0 = polynomial_curve(name, pitch, step=0.001).j_max
        j = np.linspace(0.0, 0.8 * j0, 41)
        kt, kq = four_quadrant_set(name, pitch, 1.0, 1000.0).kt_kq(j, reverse=False)
        pkt, pkq = wageningen(j, pitch, area, z)
        print(
            f"| {name} | {pitch:g} | {kt[0]:.4f} | {pkt[0]:.4f} | {100 * (kt[0] / pkt[0] - 1):+.1f} % |"
            f" {kq[0]:.5f} | {pkq[0]:.5f} | {100 * (kq[0] / pkq[0] - 1):+.1f} % |"
            f" {100 * np.max(np.abs(kt - pkt)) / pkt[0]:.1f} % |"
            f" {100 * np.max(np.abs(kq - pkq)) / pkq[0]:.1f} % |"
        )


if __name__ == "__main__":
    main()
