"""Draws docs/img/household-floorplan.png from the household's default scene.

    .venv/bin/python docs/img/household_floorplan.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from aa_framework.registry import registry  # noqa: E402

scene = registry().build("domain", "household", {}).scene("default")
pos = {"bedroom": (0, 2), "livingroom": (2.4, 2), "kitchen": (1.2, 0), "pantry": (3.6, 0), "garden": (4.8, 2)}
inside: dict[str, list[str]] = {r: [] for r in pos}
for a in scene.init:
    if a.startswith("(in-room "):
        rec, room = a[1:-1].split()[1:]
        inside[room].append(rec)
fig, ax = plt.subplots(figsize=(9, 4.6))
for i, (a, b) in enumerate(sorted({tuple(sorted(k[1:-1].split()[1:])) for k in scene.numeric})):
    (x1, y1), (x2, y2) = pos[a], pos[b]
    label = f"{scene.numeric[f'(travel {a} {b})']:g}s"
    if abs(y1 - y2) < 0.1 and abs(x1 - x2) > 3:  # would run through the room between: go around
        ax.plot([x1, x1, x2, x2], [y1 + 0.5, y1 + 0.75, y2 + 0.75, y2 + 0.5], color="#bbb", zorder=1)
        ax.text((x1 + x2) / 2, y1 + 0.75, label, fontsize=8, ha="center", va="center",
                bbox=dict(fc="white", ec="none", pad=0.5), zorder=2)
        continue
    ax.plot([x1, x2], [y1, y2], color="#bbb", zorder=1)
    t = 0.5 if abs(y1 - y2) < 0.1 else 0.35 + 0.3 * (i % 2)
    ax.text(x1 + (x2 - x1) * t, y1 + (y2 - y1) * t, label,
            fontsize=8, ha="center", va="center", bbox=dict(fc="white", ec="none", pad=0.5), zorder=2)
for room, (x, y) in pos.items():
    ax.add_patch(plt.Rectangle((x - 0.55, y - 0.5), 1.1, 1.0, fc="#eef4fb", ec="#4a6fa5", zorder=3))
    ax.text(x, y + 0.38, room, ha="center", fontsize=10, weight="bold", zorder=4)
    ax.text(x, y + 0.25, "\n".join(sorted(inside[room])), ha="center", va="top", fontsize=6.5, zorder=4)
ax.set_xlim(-0.7, 5.5)
ax.set_ylim(-0.7, 2.9)
ax.set_aspect("equal")
ax.axis("off")
ax.set_title("household: rooms, receptacles, travel times (default scene)", fontsize=10)
out = Path(__file__).with_name("household-floorplan.png")
fig.savefig(out, dpi=110, bbox_inches="tight")
print(out)
