"""The thesis's published GA results (Tables 5.2, 6.1, 7.1) and the criterion by which a
tuned cell "matches" one of them; shared by ``training.reproduce_thesis`` and
``training.sensitivity``."""

from __future__ import annotations

from quadgait_env.experiment import FREQUENCY_RANGE, STEP_HEIGHT_RANGE

VELOCITIES = (0.0125, 0.025, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
QUICK_VELOCITIES = (0.05, 0.3, 0.6)
FITNESSES = ("balance", "energy", "weighted")
TABLE_NAMES = {"balance": "table_5_2", "energy": "table_6_1", "weighted": "table_7_1"}
FIGURE_NUMBERS = {"balance": ("5.6", "5.7"), "energy": ("6.1", "6.2"), "weighted": ("7.1", "7.2")}
#: The thesis's published tables (velocity m/s: step frequency 1/s, step height m, step
#: size m), Tables 5.2, 6.1 and 7.1 — the reference our results are printed beside.
THESIS_TABLES: dict[str, dict[float, tuple[float, float, float]]] = {
    "balance": {
        0.0125: (0.8, 0.03, 0.0156),
        0.025: (1.1299, 0.0424, 0.0222),
        0.05: (0.8, 0.06, 0.0626),
        0.1: (1.1111, 0.04, 0.09),
        0.2: (0.8696, 0.08, 0.23),
        0.3: (1.1111, 0.09, 0.27),
        0.4: (1.0526, 0.07, 0.38),
        0.5: (2.451, 0.0941, 0.204),
        0.6: (2.5, 0.05, 0.24),
    },
    "energy": {
        0.0125: (0.8696, 0.03, 0.0144),
        0.025: (0.8, 0.03, 0.0312),
        0.05: (0.9091, 0.03, 0.055),
        0.1: (0.9542, 0.0324, 0.1048),
        0.2: (0.9524, 0.03, 0.21),
        0.3: (2.5, 0.03, 0.12),
        0.4: (2.5, 0.04, 0.16),
        0.5: (2.5, 0.06, 0.2),
        0.6: (2.5, 0.03, 0.24),
    },
    "weighted": {
        0.0125: (0.8, 0.03, 0.0156),
        0.025: (0.9091, 0.03, 0.0276),
        0.05: (0.9091, 0.03, 0.055),
        0.1: (0.8696, 0.03, 0.0114),
        0.2: (1.1111, 0.03, 0.18),
        0.3: (2.5, 0.04, 0.12),
        0.4: (2.5, 0.04, 0.16),
        0.5: (2.5, 0.04, 0.2),
        0.6: (2.5, 0.04, 0.24),
    },
}
FITNESS_UNITS = {"balance": "N·m", "energy": "J/m", "weighted": "N·m + J/m"}
SPEED_GROUPS = {
    "slow": (0.0125, 0.025, 0.05),
    "medium": (0.1, 0.2, 0.3),
    "high": (0.4, 0.5, 0.6),
}

#: One step of a 5-bit grid linear over eq. 5.2's frequency range, Hz (1.7 / 31 = 0.0548).
FREQUENCY_STEP = (FREQUENCY_RANGE[1] - FREQUENCY_RANGE[0]) / 31
#: One step of a 5-bit grid linear over eq. 5.2's step-height range, m (0.07 / 31 = 0.00226).
HEIGHT_STEP = (STEP_HEIGHT_RANGE[1] - STEP_HEIGHT_RANGE[0]) / 31
#: The table-match criterion, stated wherever a match count is printed.
MATCH_CRITERION = (
    "a tuned cell matches the thesis's when both its step frequency and its step height lie "
    f"within one 5-bit grid step of eq. 5.2's ranges of the thesis's values: |Δf| ≤ "
    f"{FREQUENCY_STEP:.4f} Hz and |Δh_s| ≤ {HEIGHT_STEP:.5f} m"
)


def matches(fitness: str, velocity: float, frequency: float, height: float) -> tuple[bool, bool]:
    """Whether (f, h_s) lie within one grid step of the thesis's (f, h_s) for that cell."""
    tf, th, _ = THESIS_TABLES[fitness][velocity]
    return (
        abs(frequency - tf) <= FREQUENCY_STEP + 1e-9,
        abs(height - th) <= HEIGHT_STEP + 1e-9,
    )
