"""A diagram drawn as a block diagram (SVG, PNG or PDF; matplotlib), laid out by
``cosim.output.layout``: boxes with their name, type and named ports, wires with arrows
along the signal flow, feedback drawn back under the diagram in lanes named by the
signal, and a legend of the block kinds.

Each subsystem is drawn as one box with its own ports unless asked to open it
(``cosim.output.collapse``). A block's kind (``block_kind``) picks its style (``STYLES``):
a subsystem, an FMU, a sampled block
(one with a ``sample_time`` option: it holds its outputs between samples), a block with
continuous state, a source, or a block whose outputs are all fed through from its inputs. In an SVG the text stays text and each box
has the id ``block-<name>``, so the picture can be searched and styled.
"""
from __future__ import annotations

import io
import itertools
from dataclasses import dataclass
from pathlib import Path

from cosim.core.block import Block
from cosim.core.block_options import BlockOptions
from cosim.core.diagram import NO_OPTIONS, Diagram
from cosim.output.collapse import collapsed
from cosim.output.layout import BOX_GAP, CHANNEL, COLUMN_GAP, HEADER, Box, Layout, layout

FORMATS = ("svg", "png", "pdf")
WIRE = "#333333"
FEEDBACK = "#8a3b12"
LANE_PITCH = 0.26       # vertical distance between two feedback lanes
MARGIN = 0.35


@dataclass(frozen=True)
class BlockStyle:
    """How a kind of block is drawn, and its legend entry."""

    face: str
    edge: str
    legend: str
    linestyle: str = "-"


STYLES: dict[str, BlockStyle] = {
    "subsystem": BlockStyle("#f4f1e4", "#7a6a1f", "subsystem (cosim draw --expand opens it)"),
    "fmu": BlockStyle("#fde4c8", "#b55a12", "FMU (runs itself)"),
    "sampled": BlockStyle("#ece2f6", "#6b3fa0", "sampled (holds between samples)", "--"),
    "stateful": BlockStyle("#d7e8f7", "#245a8c", "continuous state"),
    "source": BlockStyle("#e2f2dc", "#3d7a2a", "source (no inputs)"),
    "fed-through": BlockStyle("#ffffff", "#555555", "no state: outputs fed through"),
}


def block_kind(block: Block, options: BlockOptions = NO_OPTIONS) -> str:
    """The key of ``STYLES`` a block is drawn with, by its properties and its master's
    options (``Diagram.options_of``)."""
    if block.type_name == "subsystem":
        return "subsystem"
    if block.type_name == "fmu" or block.self_stepping:
        return "fmu"
    if options.sampled:
        return "sampled"
    if block.state_size:
        return "stateful"
    if not block.input_ports:
        return "source"
    return "fed-through"


def _type_label(block: Block, options: BlockOptions) -> str:
    """The type line of a box: ``transfer_function``, ``fmu (cs)``, ``gain, Ts = 0.01 s``."""
    label = block.type_name
    interface = getattr(block, "interface", None)
    if block_kind(block) == "fmu" and isinstance(interface, str):
        label += f" ({interface})"
    if options.sampled:
        label += f", Ts = {options.sample_time:g} s"
    return label


class _Router:
    """Vertical wire channels in the gaps between columns, one per net (source port).

    In each gap a net enters at one height from one side and leaves at one or more
    heights to one side (a forward wire: in from the left, out to the right; a feedback
    wire in its source's gap: out to the lane on the left; in its target's gap: in from
    the lane on the right). The channels' order is the one with the fewest crossings
    (every order tried for up to ``EXHAUSTIVE`` nets, else ordered by entry height)."""

    EXHAUSTIVE = 7

    def __init__(self, plan: Layout):
        self.plan = plan
        self.nets: dict[int, dict[str, tuple[float, str, list[tuple[float, str]]]]] = {}
        self._orders: dict[int, list[str]] = {}

    def gap(self, column: int) -> tuple[float, float]:
        """x of the left and right edge of the gap right of ``column`` (-1: left of all)."""
        plan = self.plan
        if column < 0:
            return plan.columns[0] - COLUMN_GAP, plan.columns[0]
        left = plan.columns[column] + plan.column_widths[column]
        right = plan.columns[column + 1] if column + 1 < len(plan.columns) else \
            left + COLUMN_GAP + CHANNEL * self.count(column)
        return left, right

    def claim(self, column: int, net: str, y_from: float, y_to: float,
              sides: str = "LR") -> None:
        """Ask for a channel for ``net`` in the gap right of ``column``, entering at
        ``y_from`` from side ``sides[0]`` and leaving at ``y_to`` to side ``sides[1]``
        (L or R)."""
        entries = self.nets.setdefault(column, {})
        entries.setdefault(net, (y_from, sides[0], []))[2].append((y_to, sides[1]))

    def count(self, column: int) -> int:
        """How many channels the gap right of ``column`` has."""
        return len(self.nets.get(column, ()))

    def x(self, column: int, net: str) -> float:
        """The x of ``net``'s channel in the gap right of ``column``."""
        if column not in self._orders:
            self._orders[column] = self._best_order(column)
        order = self._orders[column]
        left, right = self.gap(column)
        return left + (right - left) * (order.index(net) + 1) / (len(order) + 1)

    def _best_order(self, column: int) -> list[str]:
        """The order of the gap's channels, left to right, with the fewest crossings."""
        nets = self.nets[column]
        names = sorted(nets, key=lambda n: nets[n][0])
        if len(names) > self.EXHAUSTIVE:
            return names
        return list(min(itertools.permutations(names),
                        key=lambda order: self._crossings(column, order)))

    def _crossings(self, column: int, order) -> int:
        """How many times the wires of the gap cross with the channels in ``order``."""
        left, right = self.gap(column)
        xs = {n: left + (right - left) * (k + 1) / (len(order) + 1) for k, n in enumerate(order)}
        edge = {"L": left, "R": right}
        horizontals, verticals = [], []
        for name, (y_from, side, ends) in self.nets[column].items():
            x = xs[name]
            levels = [y_from] + [y for y, _ in ends]
            verticals.append((name, x, min(levels), max(levels)))
            for y, s in [(y_from, side)] + ends:
                horizontals.append((name, y, min(x, edge[s]), max(x, edge[s])))
        return sum(1 for a, y, x0, x1 in horizontals for b, x, y0, y1 in verticals
                   if a != b and x0 < x < x1 and y0 < y < y1)


def _paths(plan: Layout) -> tuple[list[tuple[str, list[tuple[float, float]], bool]],
                                  dict[str, float]]:
    """Each wire as (net, polyline, feedback), and the y of each feedback lane by net."""
    boxes, router = plan.boxes, _Router(plan)
    bottom = max([b.y + b.height for b in boxes.values()]
                 + [y for _, y in plan.points.values()]) + BOX_GAP
    lanes: dict[str, float] = {}
    top = min(b.y for b in boxes.values()) - BOX_GAP
    span = lambda w: abs(boxes[w.connection.source.block].layer   # noqa: E731
                         - boxes[w.connection.target.block].layer)
    for wire in sorted((w for w in plan.wires if w.feedback), key=span):
        net = f"{wire.connection.source.block}.{wire.connection.source.port}"
        lanes.setdefault(net, bottom + LANE_PITCH * len(lanes))
    above = 0
    for wire in sorted((w for w in plan.wires if w.over), key=span):
        net = f"{wire.connection.source.block}.{wire.connection.source.port}"
        if net not in lanes:
            lanes[net] = top - LANE_PITCH * above
            above += 1
    legs = []    # (net, stops, feedback, source column, target gap or wire index, route)
    for k, wire in enumerate(plan.wires):
        c = wire.connection
        source, target = boxes[c.source.block], boxes[c.target.block]
        net = f"{c.source.block}.{c.source.port}"
        start = (source.x + source.width, source.output_y(c.source.port))
        end = (target.x, target.input_y(c.target.port))
        if wire.feedback or wire.over:
            sides = ("LL", "RR") if wire.feedback else ("LR", "LR")
            router.claim(source.layer, net, start[1], lanes[net], sides[0])
            router.claim(target.layer - 1, net + "<", lanes[net], end[1], sides[1])
            legs.append((net, [start, end], wire.feedback, source.layer, target.layer - 1,
                         "lane"))
            continue
        stops = [start]
        for point in wire.waypoints:
            px, py = plan.points[point]
            column = plan.columns.index(px)
            stops += [(px, py), (px + plan.column_widths[column], py)]
        stops.append(end)
        names = [net] + wire.waypoints
        for i in range(0, len(stops) - 1, 2):
            router.claim(source.layer + i // 2, names[i // 2], stops[i][1], stops[i + 1][1])
        legs.append((net, stops, False, source.layer, k, "forward"))
    paths = []
    for net, stops, is_feedback, column, extra, route in legs:
        if route == "lane":
            (x0, y0), (x1, y1) = stops
            out_x, in_x = router.x(column, net), router.x(extra, net + "<")
            lane = lanes[net]
            line = [(x0, y0), (out_x, y0), (out_x, lane), (in_x, lane), (in_x, y1), (x1, y1)]
        else:
            line = [stops[0]]
            names = [net] + [p for p in plan.wires[extra].waypoints]
            for i in range(0, len(stops) - 1, 2):
                (xa, ya), (xb, yb) = stops[i], stops[i + 1]
                gap_column = column + i // 2
                channel = router.x(gap_column, names[i // 2])
                line += [(channel, ya), (channel, yb), (xb, yb)]
                if i + 2 < len(stops):
                    line.append(stops[i + 2])
        paths.append((net, line, is_feedback))
    return paths, lanes


def _junctions(paths) -> list[tuple[float, float]]:
    """Points where one net branches: three or more directions leave them along its wires."""
    dots = []
    for net in sorted({p[0] for p in paths}):
        segments = {(a, b) for n, line, _ in paths if n == net
                    for a, b in zip(line, line[1:]) if a != b}
        points = {p for segment in segments for p in segment}
        for p in sorted(points):
            directions = set()
            for a, b in segments:
                if p in (a, b):
                    other = b if p == a else a
                    directions.add(_direction(p, other))
                elif _inside(p, a, b):
                    directions |= {_direction(p, a), _direction(p, b)}
            if len(directions) >= 3:
                dots.append(p)
    return dots


def _direction(p, q) -> str:
    """Which way q lies from p along a horizontal or vertical segment."""
    if p[0] == q[0]:
        return "down" if q[1] > p[1] else "up"
    return "right" if q[0] > p[0] else "left"


def _inside(p, a, b) -> bool:
    """True if ``p`` lies strictly inside the horizontal or vertical segment a-b."""
    if a[0] == b[0] == p[0]:
        return min(a[1], b[1]) < p[1] < max(a[1], b[1])
    if a[1] == b[1] == p[1]:
        return min(a[0], b[0]) < p[0] < max(a[0], b[0])
    return False


def _draw_box(axes, box: Box, block: Block, options: BlockOptions) -> None:
    """One block: the box, its name and type, its port labels."""
    from matplotlib.patches import FancyBboxPatch

    style = STYLES[block_kind(block, options)]
    patch = FancyBboxPatch((box.x, box.y), box.width, box.height,
                           boxstyle="round,pad=0,rounding_size=0.06", facecolor=style.face,
                           edgecolor=style.edge, linewidth=1.2, linestyle=style.linestyle,
                           zorder=3)
    patch.set_gid(f"block-{box.name}")
    axes.add_patch(patch)
    middle = box.x + box.width / 2
    axes.text(middle, box.y + 0.16, box.name, ha="center", va="center", fontsize=9,
              fontweight="bold", zorder=4)
    axes.text(middle, box.y + 0.33, _type_label(block, options), ha="center", va="center",
              fontsize=7, style="italic", color="#555555", zorder=4)
    axes.plot([box.x + 0.06, box.x + box.width - 0.06], [box.y + HEADER - 0.05] * 2,
              color=style.edge, linewidth=0.5, alpha=0.5, zorder=4)
    for port in box.inputs:
        axes.text(box.x + 0.08, box.input_y(port), port, ha="left", va="center",
                  fontsize=7.5, zorder=4)
    for port in box.outputs:
        axes.text(box.x + box.width - 0.08, box.output_y(port), port, ha="right",
                  va="center", fontsize=7.5, zorder=4)


def _draw_wires(axes, plan: Layout) -> float:
    """Every wire, its arrow, the branch dots and the lanes' names; returns the highest
    and the lowest y drawn."""
    paths, lanes = _paths(plan)
    for net, line, is_feedback in paths:
        color = FEEDBACK if is_feedback else WIRE
        xs, ys = zip(*line)
        axes.plot(xs, ys, color=color, linewidth=0.9, solid_joinstyle="miter", zorder=2)
        axes.annotate("", xy=line[-1], xytext=(line[-1][0] - 0.14, line[-1][1]),
                      arrowprops={"arrowstyle": "-|>", "color": color, "lw": 0.9,
                                  "shrinkA": 0, "shrinkB": 0, "mutation_scale": 9},
                      zorder=5)
    for x, y in _junctions(paths):
        axes.plot([x], [y], "o", color=WIRE, markersize=3.2, zorder=5)
    for net, y in lanes.items():
        lane = [(line, fb) for n, line, fb in paths if n == net and len(line) == 6
                and line[2][1] == y]
        xs = [x for line, _ in lane for x, _ in line[2:4]]
        axes.text((min(xs) + max(xs)) / 2, y - 0.04, net, ha="center", va="bottom",
                  fontsize=7, color=FEEDBACK if lane[0][1] else WIRE, zorder=5,
                  bbox={"facecolor": "white", "edgecolor": "none", "pad": 0.6})
    lowest = max([b.y + b.height for b in plan.boxes.values()] + list(lanes.values()))
    highest = min([b.y for b in plan.boxes.values()] + [y - 0.2 for y in lanes.values()])
    return highest, lowest


def draw(diagram: Diagram, path: str | Path | None = None, fmt: str | None = None,
         expand: bool | set[str] = frozenset()):
    """Draw ``diagram``; write it to ``path`` (format from its suffix, or ``fmt``) if
    given. Each subsystem is one box unless ``expand`` names it (True: every one; see
    ``cosim.output.collapse``). Returns the matplotlib figure (made without pyplot: it
    leaves the backend of a notebook or a GUI alone)."""
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    diagram = collapsed(diagram, expand)
    plan = layout(diagram)
    with matplotlib.rc_context({"svg.fonttype": "none", "font.family": "DejaVu Sans",
                                "svg.hashsalt": "cosim"}):     # the same ids each time
        figure = Figure()
        axes = figure.add_axes((0, 0, 1, 1))
        axes.set_axis_off()
        for name, box in plan.boxes.items():
            _draw_box(axes, box, diagram.blocks[name], diagram.options_of(name))
        highest, lowest = _draw_wires(axes, plan)
        right = max(max(b.x + b.width for b in plan.boxes.values()),
                    max(x for line in axes.lines for x in line.get_xdata()))
        left = min(min(x for line in axes.lines for x in line.get_xdata()), 0.0)
        title = 0.45 if diagram.title else 0.1
        legend = 0.5
        width = right - left + 2 * MARGIN
        height = lowest - highest + title + legend + 2 * MARGIN
        figure.set_size_inches(width, height)
        axes.set_xlim(left - MARGIN, right + MARGIN)
        axes.set_ylim(lowest + MARGIN + legend, highest - title - MARGIN)
        if diagram.title:
            axes.text((left + right) / 2, highest - title - MARGIN / 2 + 0.12, diagram.title,
                      ha="center", va="center", fontsize=10)
        kinds = [k for k in STYLES if any(block_kind(b, diagram.options_of(n)) == k
                                          for n, b in diagram.blocks.items())]
        handles = [Patch(facecolor=STYLES[k].face, edgecolor=STYLES[k].edge,
                         linestyle=STYLES[k].linestyle, label=STYLES[k].legend) for k in kinds]
        if any(w.feedback for w in plan.wires):
            from matplotlib.lines import Line2D
            handles.append(Line2D([], [], color=FEEDBACK, linewidth=0.9, label="feedback"))
        figure.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7.5,
                      frameon=False, bbox_to_anchor=(0.5, 0.1 / height))
        if path is not None:
            _write(figure, Path(path), fmt)
    return figure


def _write(figure, path: Path, fmt: str | None) -> None:
    """Save the drawing (PNG at 150 dpi)."""
    fmt = fmt or path.suffix.lstrip(".").lower()
    stamp = {"metadata": {"Date": None}} if fmt in ("svg", "pdf") else {}   # reproducible
    figure.savefig(path, format=fmt, dpi=150, **stamp)


def diagram_svg(diagram: Diagram) -> str:
    """The drawing as SVG text (a notebook's HTML repr of a diagram)."""
    import matplotlib

    buffer = io.StringIO()
    figure = draw(diagram)
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        figure.savefig(buffer, format="svg")
    text = buffer.getvalue()
    svg = text[text.index("<svg"):]
    return svg.replace("<svg ", "<svg style=\"max-width:100%;height:auto\" ", 1)
