"""The lab 3 comparison: measured tool position r against predicted d (error = ||r - d||).

>>> row = compare((0, 0, 0, 0, 0), measured_cm=(57.0, 11.0, 9.0), predicted_cm=(57.67, 11.0, 9.21))
>>> round(row.error_cm, 3)
0.702
>>> comparison_csv([row]).splitlines()[0]
'theta1_deg,theta2_deg,theta3_deg,theta4_deg,theta5_deg,r_x_cm,r_y_cm,r_z_cm,d_x_cm,d_y_cm,d_z_cm,error_cm'
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Comparison:
    """One line of the lab 3 report table (world frame, cm)."""

    angles_deg: tuple[float, ...]
    measured_cm: tuple[float, float, float]
    predicted_cm: tuple[float, float, float]

    @property
    def error_cm(self) -> float:
        return math.dist(self.measured_cm, self.predicted_cm)


def compare(angles_deg: Sequence[float], measured_cm: Sequence[float], predicted_cm: Sequence[float]) -> Comparison:
    return Comparison(
        angles_deg=tuple(float(a) for a in angles_deg),
        measured_cm=(float(measured_cm[0]), float(measured_cm[1]), float(measured_cm[2])),
        predicted_cm=(float(predicted_cm[0]), float(predicted_cm[1]), float(predicted_cm[2])),
    )


def comparison_csv(rows: Iterable[Comparison]) -> str:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(
        [f"theta{i}_deg" for i in range(1, 6)]
        + ["r_x_cm", "r_y_cm", "r_z_cm", "d_x_cm", "d_y_cm", "d_z_cm", "error_cm"]
    )
    for row in rows:
        writer.writerow(
            [f"{a:g}" for a in row.angles_deg]
            + [f"{v:.3f}" for v in (*row.measured_cm, *row.predicted_cm)]
            + [f"{row.error_cm:.3f}"]
        )
    return out.getvalue()
