"""Plots `pnvs missing-rate --csv` output: pixel missing rate after splatting vs distance.

Usage: python plot_missing_rate.py RATES.csv OUT.png [TITLE]
"""

import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for upsampling, label in [("none", "splat, no upsampling"), ("2x", "splat of the 2× upsampled source")]:
        pts = [(float(r["distance_m"]), 100 * float(r["missing_rate"])) for r in rows if r["upsampling"] == upsampling]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
    ax.set_xlabel("camera translation (m)")
    ax.set_ylabel("pixel missing rate (%)")
    ax.set_title(sys.argv[3] if len(sys.argv) > 3 else "Missing pixels after splatting with ground-truth depth")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
