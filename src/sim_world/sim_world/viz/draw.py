"""One frame of a Scene as a PIL image: grid, zones, region, routes, trails, tasks, UAVs and a
caption with the tick, success and payments (no rclpy). North (+y) is up."""
from __future__ import annotations

import math

from PIL import Image, ImageDraw, ImageFont

from . import style
from .scene import Scene

BACKGROUND, OBSTACLE, GRID_LINE, INK = (245, 245, 245), (45, 45, 45), (225, 225, 225), (20, 20, 20)
CAPTION_PX = 34


def cell_px_for(size: int, target_px: int = 360) -> int:
    """Pixels per cell so that the grid is about target_px wide (at least 6)."""
    return max(6, target_px // max(1, size))


class FrameDrawer:
    """Draws frames of one map at `cell_px` pixels per cell; the static layer is drawn once."""

    def __init__(self, scene: Scene, cell_px: int):
        grid = scene.grid
        self.g, self.px = grid.size, int(cell_px)
        side = self.g * self.px
        self.font = ImageFont.load_default(size=max(9, min(14, self.px)))
        self.small = ImageFont.load_default(size=max(8, min(11, self.px - 1)))
        self.base = Image.new("RGB", (side, side + CAPTION_PX), BACKGROUND)
        d = ImageDraw.Draw(self.base)
        cx, cy = self._centre(grid.region_center)
        r = (grid.region_radius + 0.5) * self.px
        d.ellipse([cx - r, cy - r, cx + r, cy + r], fill=style.rgb255(style.REGION_COLOR),
                  outline=style.rgb255((*style.REGION_COLOR[:3], 1.0)), width=2)
        zone = style.rgb255(style.ZONE_COLORS[grid.penalty_zones])
        for c in grid.restricted:
            d.rectangle(self._box(c), fill=zone)
        for c in grid.obstacles:
            d.rectangle(self._box(c), fill=OBSTACLE)
        for i in range(self.g + 1):
            d.line([(i * self.px, 0), (i * self.px, side)], fill=GRID_LINE)
            d.line([(0, i * self.px), (side, i * self.px)], fill=GRID_LINE)

    def _centre(self, cell):
        return ((cell[0] + 0.5) * self.px, (self.g - cell[1] - 0.5) * self.px)

    def _box(self, cell, inset: float = 0.0):
        x, y = cell[0] * self.px, (self.g - 1 - cell[1]) * self.px
        k = inset * self.px
        return [x + k, y + k, x + self.px - 1 - k, y + self.px - 1 - k]

    def draw(self, scene: Scene) -> Image.Image:
        img = self.base.copy()
        d = ImageDraw.Draw(img)
        for uav_id, route in scene.routes.items():
            kind = scene.uavs[uav_id].owner_kind if uav_id in scene.uavs else ""
            if len(route) > 1:
                d.line([self._centre(c) for c in route], fill=style.rgb255(style.route_color(kind)),
                       width=max(1, self.px // 6))
        for t in scene.tasks:
            color = style.TASK_COLORS.get(t.state, style.TASK_COLORS[style.TASK_QUEUED])
            x, y = self._centre(t.goal)
            r = 0.38 * self.px
            d.polygon([(x, y - r), (x + r, y), (x, y + r), (x - r, y)], fill=style.rgb255(color), outline=INK)
        for u in scene.uavs.values():
            color = style.uav_color(u.owner_kind, u.state)
            if len(u.trail) > 1:
                d.line([self._centre(c) for c in u.trail], fill=style.rgb255((*color[:3], 0.45)),
                       width=max(1, self.px // 5))
        for u in scene.uavs.values():
            color = style.rgb255(style.uav_color(u.owner_kind, u.state))
            x, y = self._centre(u.cell)
            r = 0.42 * self.px
            d.ellipse([x - r, y - r, x + r, y + r], fill=color, outline=INK)
            d.text((x + r + 1, y - r - 2), u.uav_id.rsplit("_", 1)[-1], fill=INK, font=self.small)
        self._caption(d, scene)
        return img

    def _caption(self, d: ImageDraw.ImageDraw, scene: Scene) -> None:
        side = self.g * self.px
        delivered, total = scene.delivered()
        result = scene.result()
        success = (result.success if result is not None and not math.isnan(result.success)
                   else (delivered / total if total else math.nan))
        t_max = scene.grid.t_max
        line1 = (f"episode {scene.episode}  tick {scene.tick}/{t_max}  delivered {delivered}/{total}  "
                 f"success {success:.2f}")
        if result is not None and not math.isnan(result.total_payment):
            paid = " ".join(f"{k.rsplit('_', 1)[-1]}:{v:.1f}" for k, v in sorted(result.payments.items()))
            line2 = f"payments P={result.total_payment:.2f}  G={result.gini:.2f}  {paid}"
        else:
            line2 = "payments: at the episode's end"
        d.text((4, side + 3), line1, fill=INK, font=self.font)
        d.text((4, side + 3 + CAPTION_PX // 2), line2, fill=INK, font=self.small)
