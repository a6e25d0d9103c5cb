"""The free wake beside the prescribed one: the swims of a layup run both ways, their numbers
side by side, the two wakes at the end of the last cycle, and the free wake's cycle animated
(its roll-up)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cases import ResultCase
from .large import moved
from .plots import pyplot, save
from .swim import draw_views, swim_box, animation_swim, swim_frames


def free_and_prescribed(prescribed: list[ResultCase], free: list[ResultCase], out: Path) -> list[str]:
    """For each layup swum with both wakes: efficiency, thrust, power and lift, how far each
    moved, the two wakes' pictures and the free one's GIF."""
    pairs = [(c, d) for d in free for c in prescribed if c.name == d.name and c.model == d.model]
    if not pairs:
        return []
    F, P = pairs[0][0].swim["units"]["thrust"], pairs[0][0].swim["units"]["power"]
    lines = ["The same swims with the wake moved by the stream alone (`prescribed`, the default) and by the stream "
             "and the velocity the fin and the wake induce (`free`: the wake rolls up; Krasny's smoothing in 2D, "
             "cored segments in 3D).", "",
             f"| case | efficiency prescribed | free | moved | thrust prescribed [{F}] | free | moved | "
             f"power prescribed [{P}] | free | moved | lift rms prescribed | free | moved |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c, d in pairs:
        a, b = c.swim["attrs"], d.swim["attrs"]
        row = [f"{c.name}" + (" (3D)" if c.model == "3d" else "")]
        for k, fmt in (("efficiency", ".3f"), ("mean_thrust", ".4g"), ("mean_power", ".4g"), ("lift_rms", ".4g")):
            row += [format(a[k], fmt), format(b[k], fmt), moved(a[k], b[k])]
        lines.append("| " + " | ".join(row) + " |")
    lines.append("")
    for c, d in pairs:
        lines += [f"The wakes of {c.name} at the end of the last cycle, prescribed and free:", "",
                  f"![{c.name} prescribed and free wake]({figure_two_wakes(c, d, out)})", "",
                  f"The free wake's last cycle: ![{c.name} free wake]({animation_swim(d, out, f'swim_{d.name}-free.gif')})", ""]
    return lines


def figure_two_wakes(prescribed: ResultCase, free: ResultCase, out: Path) -> str:
    """The two wakes at the end of the last cycle, one above the other, on one colour scale (a
    plate also from above)."""
    frames = [swim_frames(c.path) for c in (prescribed, free)]
    scale = max(float(np.abs(fr["strengths"]).max()) for fr in frames) or 1.0
    box = np.max([swim_box(fr) for fr in frames], axis=0)
    box[0::2] = np.min([swim_box(fr) for fr in frames], axis=0)[0::2]
    plt = pyplot()
    rows = 2 if "outline" in frames[0] else 1                   # a plate: from the side and from above
    fig, axes = plt.subplots(2 * rows, 1, figsize=(11, 3.4 * 2 * rows), constrained_layout=True, squeeze=False)
    for k, (c, fr) in enumerate(zip((prescribed, free), frames)):
        views = list(axes[k * rows:(k + 1) * rows, 0])
        draw_views(views, fr, len(fr["time"]) - 1, scale, tuple(box))
        views[0].set_title(f"{c.name}, {('prescribed', 'free')[k]} wake, t = {fr['time'][-1]:.2f} s", fontsize=9)
    name = f"wakes_{prescribed.name}.png"
    save(fig, out / name)
    return name
