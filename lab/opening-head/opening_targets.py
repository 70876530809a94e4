"""Write a store's opening targets, the labels of the student's opening head.

    python lab/opening-head/opening_targets.py STORE.zarr OUT.npy

For each recorded step: where the nearest wall's opening is in that step's depth frame,
normalised image coordinates (NaN: none in view); see ``lab/narrow-gap/code/openings.py``
(removed from the package with the opening head). A
training config names the files in ``opening_targets``, one per store in ``dataset``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "narrow-gap" / "code"))
from openings import save_opening_targets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store")
    parser.add_argument("out")
    args = parser.parse_args()
    targets = save_opening_targets(args.store, args.out)
    seen = np.isfinite(targets[:, 0])
    print(f"{args.out}: {len(targets)} steps, an opening in view at {int(seen.sum())} "
          f"({seen.mean():.1%})")


if __name__ == "__main__":
    main()
