"""The paper's published numbers (its Tables III–VI), which our tables sit beside."""

from __future__ import annotations

#: the paper's figures (SR %, D2NO m, TL m, CT ms): Tables III (MPC, PILOT, PILOT-S), IV
#: (PILOT-H5, PILOT-H15), V (PILOT-A) and VI (fixed-wing) of paper/pilot-paper.tex, and Table
#: III's external planners (EGO-Planner in C++, NavRL; their setups are not stated), simulated
#: in Isaac Sim on a workstation (Intel Xeon Gold 5218R, NVIDIA RTX A6000). PILOT-S flies no
#: Narrow Gap trial (no metric). Table V prints PILOT's Sparse TL as 20.456 and permutes its
#: CTs against Table III (typos: PILOT is Table III's throughout).
PAPER: dict[str, dict[str, dict[str, tuple[float | None, ...]]]] = {
    "quadrotor": {  # Tables III–V
        "sparse": {
            "EGO-Planner": (100, 0.449, 20.531, 5.756),
            "NavRL": (22, 0.355, 21.133, 2.393),
            "MPC": (100, 0.646, 20.211, 53.779),
            "PILOT": (100, 0.458, 20.546, 8.593),
            "PILOT-S": (100, 0.397, 20.597, 4.654),
            "PILOT-H5": (100, 0.383, 20.553, 8.362),
            "PILOT-H15": (100, 0.456, 20.608, 8.738),
            "PILOT-A": (100, 0.422, 20.352, 8.636),
        },
        "moderate": {
            "EGO-Planner": (79, 0.29, 20.555, 5.406),
            "NavRL": (95, 0.298, 21.585, 2.191),
            "MPC": (100, 0.602, 20.282, 54.379),
            "PILOT": (100, 0.424, 20.559, 8.816),
            "PILOT-S": (93, 0.418, 20.684, 4.341),
            "PILOT-H5": (96, 0.380, 20.740, 8.280),
            "PILOT-H15": (97, 0.409, 20.618, 8.503),
            "PILOT-A": (93, 0.413, 20.438, 8.556),
        },
        "dense": {
            "EGO-Planner": (78, 0.359, 21.555, 6.368),
            "NavRL": (63, 0.19, 21.06, 2.192),
            "MPC": (100, 0.519, 20.860, 55.200),
            "PILOT": (96, 0.393, 20.934, 8.752),
            "PILOT-S": (82, 0.350, 21.127, 4.596),
            "PILOT-H5": (86, 0.307, 21.114, 8.614),
            "PILOT-H15": (89, 0.329, 21.127, 8.782),
            "PILOT-A": (90, 0.358, 21.129, 8.753),
        },
        "tilted": {
            "EGO-Planner": (74, 0.284, 20.558, 5.391),
            "NavRL": (95, 0.287, 21.57, 2.168),
            "MPC": (100, 0.603, 20.279, 55.671),
            "PILOT": (91, 0.417, 20.577, 8.696),
            "PILOT-S": (83, 0.409, 20.646, 4.691),
        },
        "cube": {
            "EGO-Planner": (88, 0.283, 20.574, 5.566),
            "NavRL": (97, 0.313, 21.12, 2.107),
            "MPC": (100, 0.603, 20.280, 55.827),
            "PILOT": (97, 0.437, 20.536, 8.971),
            "PILOT-S": (93, 0.422, 20.624, 4.927),
        },
        "narrow_gap": {
            "EGO-Planner": (100, 0.331, 20.875, 6.036),
            "NavRL": (81, 0.183, 20.856, 2.168),
            "MPC": (100, 0.679, 20.635, 53.046),
            "PILOT": (83, 0.406, 20.928, 8.759),
            "PILOT-S": (0, None, None, None),
        },
    },
    "fixedwing": {  # Table VI
        "sparse": {
            "MPC": (100, 3.102, 100.159, 51.914),
            "PILOT": (100, 2.441, 100.148, 8.272),
            "PILOT-S": (100, 2.426, 100.257, 4.290),
        },
        "moderate": {
            "MPC": (100, 2.041, 100.238, 58.734),
            "PILOT": (100, 1.818, 100.308, 8.683),
            "PILOT-S": (99, 1.774, 100.421, 4.139),
        },
        "dense": {
            "MPC": (100, 1.681, 100.444, 51.402),
            "PILOT": (98, 1.651, 100.483, 8.597),
            "PILOT-S": (93, 1.474, 100.542, 4.309),
        },
    },
}
