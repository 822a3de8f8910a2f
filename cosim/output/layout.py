"""Where each block of a diagram goes in a drawing: a layered layout along the signal flow.

The blocks are laid out left to right in columns (layers), in the manner of Sugiyama's
method, with networkx for the graph:

1. feedback: a depth-first walk from the sources (blocks without inputs) marks the
   connections that go back against the flow (``plant.q -> reference.q``); they are drawn
   back under the diagram, the others left to right;
2. layers: each block one column right of the furthest block that feeds it; a source sits
   just left of the first block it feeds (the disturbance beside the actuator, not far
   left);
3. a connection that spans two columns passes through a waypoint in the column between,
   so it runs between the boxes, not through them; one that spans more is drawn over the
   diagram in a lane of its own;
4. order: within each column the blocks and waypoints are ordered by the mean height of
   what they connect to (a few sweeps left to right and back), which removes most
   crossings;
5. heights: each box is moved towards the ports it connects to (straight lines where
   possible), keeping the column's order and a gap between boxes.

Sizes are in inches of the final figure, so text sizes in points match the boxes.

Why not a layout engine: graphviz's binaries are not on a fresh machine (and pygraphviz
needs them and a compiler), the pip-only Sugiyama packages are barely maintained, while
networkx and matplotlib are already dependencies and these steps are a few hundred lines.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx

from cosim.core.diagram import Connection, Diagram

PORT_PITCH = 0.24      # vertical distance between two ports of a box
HEADER = 0.46          # the box's title (name, type) above its first port
CHAR = 0.062           # width of one character of the port labels (8 pt)
TITLE_CHAR = 0.08      # width of one character of the block's name (9 pt bold)
BOX_GAP = 0.34         # vertical gap between two boxes of a column
COLUMN_GAP = 0.7       # horizontal gap between two columns (before the channels)
CHANNEL = 0.1          # horizontal distance between two vertical wires in one gap
SWEEPS = 8             # ordering sweeps (each: left to right, then right to left)
LONGEST_WAYPOINTS = 1  # a wire needing more waypoints than this goes over the diagram


@dataclass
class Box:
    """A block's box: its column, size, and (after ``place``) its top-left corner."""

    name: str
    inputs: list[str]
    outputs: list[str]
    layer: int = 0
    width: float = 1.6
    height: float = 1.0
    x: float = 0.0
    y: float = 0.0             # top edge; y grows downwards

    def input_y(self, port: str) -> float:
        """The height of input ``port`` on the box's left edge."""
        return self.y + HEADER + (self.inputs.index(port) + 0.5) * PORT_PITCH

    def output_y(self, port: str) -> float:
        """The height of output ``port`` on the box's right edge."""
        return self.y + HEADER + (self.outputs.index(port) + 0.5) * PORT_PITCH


@dataclass
class Wire:
    """One connection: from an output port through waypoints (x, y) into an input port."""

    connection: Connection
    feedback: bool
    waypoints: list[str] = field(default_factory=list)   # names of the waypoint nodes
    over: bool = False          # drawn over the diagram (a long forward wire)


@dataclass
class Layout:
    """Boxes by block name, wires, waypoint positions and the columns' left edges."""

    boxes: dict[str, Box]
    wires: list[Wire]
    points: dict[str, tuple[float, float]]     # waypoint name -> (x, y)
    columns: list[float]                       # x of each column's left edge
    column_widths: list[float]


def _box(diagram: Diagram, name: str) -> Box:
    """A box sized for the block's name, type and port labels."""
    block = diagram.blocks[name]
    inputs = [p.name for p in block.input_ports]
    outputs = [p.name for p in block.output_ports]
    longest_in = max((len(p) for p in inputs), default=0)
    longest_out = max((len(p) for p in outputs), default=0)
    width = max(len(name) * TITLE_CHAR, len(block.type_name) * CHAR,
                (longest_in + longest_out) * CHAR + 0.35, 1.1) + 0.3
    height = HEADER + max(len(inputs), len(outputs), 1) * PORT_PITCH + 0.08
    return Box(name, inputs, outputs, width=width, height=height)


def feedback_connections(diagram: Diagram) -> set[int]:
    """Indices of the connections drawn as feedback: those a depth-first walk from the
    sources (in diagram order) meets going back to a block it is still inside."""
    successors: dict[str, list[tuple[int, str]]] = {name: [] for name in diagram.blocks}
    for i, c in enumerate(diagram.connections):
        successors[c.source.block].append((i, c.target.block))
    sources = [n for n, b in diagram.blocks.items() if not b.input_ports]
    order = sources + [n for n in diagram.blocks if n not in sources]
    state: dict[str, str] = {}
    back: set[int] = set()
    for root in order:
        if root in state:
            continue
        stack = [(root, iter(successors[root]))]
        state[root] = "open"
        while stack:
            node, children = stack[-1]
            for index, child in children:
                if state.get(child) == "open":
                    back.add(index)
                elif child not in state:
                    state[child] = "open"
                    stack.append((child, iter(successors[child])))
                    break
            else:
                state[node] = "done"
                stack.pop()
    return back


def _layers(diagram: Diagram, forward: list[Connection]) -> dict[str, int]:
    """Column of each block: one right of its furthest feeder; sources just left of the
    first block they feed."""
    graph = nx.MultiDiGraph()
    graph.add_nodes_from(diagram.blocks)
    graph.add_edges_from((c.source.block, c.target.block) for c in forward)
    layer = {}
    for name in nx.topological_sort(graph):
        layer[name] = max((layer[p] + 1 for p in graph.predecessors(name)), default=0)
    for name in graph.nodes:
        successors = list(graph.successors(name))
        if not list(graph.predecessors(name)) and successors:
            layer[name] = max(min(layer[s] for s in successors) - 1, 0)
    return layer


def layout(diagram: Diagram) -> Layout:
    """The layered layout of ``diagram``."""
    back = feedback_connections(diagram)
    boxes = {name: _box(diagram, name) for name in diagram.blocks}
    forward = [c for i, c in enumerate(diagram.connections) if i not in back]
    for name, layer in _layers(diagram, forward).items():
        boxes[name].layer = layer
    wires = [Wire(c, i in back) for i, c in enumerate(diagram.connections)]
    columns: list[list[str]] = [[] for _ in range(max(b.layer for b in boxes.values()) + 1)]
    for name in diagram.blocks:
        columns[boxes[name].layer].append(name)
    neighbours: dict[str, list[str]] = {n: [] for n in diagram.blocks}
    for k, wire in enumerate(wires):
        if wire.feedback:
            continue
        source, target = wire.connection.source.block, wire.connection.target.block
        if boxes[target].layer - boxes[source].layer - 1 > LONGEST_WAYPOINTS:
            wire.over = True
            continue
        chain = [source]
        for layer in range(boxes[source].layer + 1, boxes[target].layer):
            point = f"~{k}.{layer}"
            wire.waypoints.append(point)
            columns[layer].append(point)
            neighbours[point] = []
            chain.append(point)
        chain.append(target)
        for a, b in zip(chain, chain[1:]):
            neighbours[a].append(b)
            neighbours[b].append(a)
    _order(columns, neighbours)
    return _place(boxes, wires, columns, neighbours)


def _order(columns: list[list[str]], neighbours: dict[str, list[str]]) -> None:
    """Reorder each column by the mean position of its neighbours (barycentre sweeps)."""
    def position() -> dict[str, float]:
        return {n: i / max(len(col), 1) for col in columns for i, n in enumerate(col)}

    for sweep in range(2 * SWEEPS):
        indices = range(1, len(columns)) if sweep % 2 == 0 else range(len(columns) - 2, -1, -1)
        for c in indices:
            where = position()
            side = c - 1 if sweep % 2 == 0 else c + 1
            side_nodes = set(columns[side])

            def barycentre(node: str) -> float:
                near = [where[n] for n in neighbours[node] if n in side_nodes]
                return sum(near) / len(near) if near else where[node]
            columns[c].sort(key=barycentre)


def _place(boxes: dict[str, Box], wires: list[Wire], columns: list[list[str]],
           neighbours: dict[str, list[str]]) -> Layout:
    """Column x positions, then box heights pulled towards what they connect to."""
    channels = _channel_counts(boxes, wires, len(columns))
    widths = [max((boxes[n].width for n in col if n in boxes), default=0.4) for col in columns]
    lefts, x = [], 0.0
    for c, width in enumerate(widths):
        lefts.append(x)
        x += width + COLUMN_GAP + CHANNEL * channels[c]
    heights = {n: boxes[n].height if n in boxes else 0.0 for col in columns for n in col}
    y: dict[str, float] = {}
    for col in columns:                     # first: stacked
        top = 0.0
        for n in col:
            y[n] = top
            top += heights[n] + BOX_GAP
    for _ in range(12):                     # then: towards the neighbours' ports
        for col in columns:
            wanted = [_wanted_top(n, y, boxes, wires, neighbours) for n in col]
            _pack(col, wanted, heights, y)
    low = min(y.values())
    for n in y:
        y[n] -= low
    points = {}
    for c, col in enumerate(columns):
        for n in col:
            if n in boxes:
                boxes[n].x = lefts[c] + (widths[c] - boxes[n].width) / 2
                boxes[n].y = y[n]
            else:
                points[n] = (lefts[c], y[n])
    return Layout(boxes, wires, points, lefts, widths)


def _channel_counts(boxes: dict[str, Box], wires: list[Wire], n_columns: int) -> list[int]:
    """How many distinct sources run a vertical wire in the gap right of each column."""
    nets: list[set[str]] = [set() for _ in range(n_columns + 1)]
    for wire in wires:
        c = wire.connection
        source = f"{c.source.block}.{c.source.port}"
        nets[boxes[c.source.block].layer].add(source)
        if wire.feedback or wire.over:
            nets[max(boxes[c.target.block].layer - 1, 0)].add(source + "<")
    return [len(n) for n in nets]


def _wanted_top(node: str, y: dict[str, float], boxes: dict[str, Box], wires: list[Wire],
                neighbours: dict[str, list[str]]) -> float:
    """The top edge that would put ``node``'s ports level with the ports they connect to."""
    if node not in boxes:                   # a waypoint: level with its chain's neighbours
        return sum(_port_level(n, node, y, boxes, wires) for n in neighbours[node]) \
            / max(len(neighbours[node]), 1)
    box, offsets = boxes[node], []
    for wire in wires:
        if wire.feedback or wire.over:
            continue
        c = wire.connection
        if c.target.block == node:
            other = wire.waypoints[-1] if wire.waypoints else c.source.block
            own = HEADER + (box.inputs.index(c.target.port) + 0.5) * PORT_PITCH
            offsets.append(_level(other, c.source.port, "out", y, boxes) - own)
        if c.source.block == node:
            other = wire.waypoints[0] if wire.waypoints else c.target.block
            own = HEADER + (box.outputs.index(c.source.port) + 0.5) * PORT_PITCH
            offsets.append(_level(other, c.target.port, "in", y, boxes) - own)
    return sum(offsets) / len(offsets) if offsets else y[node]


def _level(node: str, port: str, side: str, y: dict[str, float],
           boxes: dict[str, Box]) -> float:
    """The height of ``port`` of box ``node`` (or of waypoint ``node``) with tops ``y``."""
    if node not in boxes:
        return y[node]
    ports = boxes[node].outputs if side == "out" else boxes[node].inputs
    return y[node] + HEADER + (ports.index(port) + 0.5) * PORT_PITCH


def _port_level(neighbour: str, point: str, y: dict[str, float], boxes: dict[str, Box],
                wires: list[Wire]) -> float:
    """The height at which the wire through waypoint ``point`` meets ``neighbour``."""
    if neighbour not in boxes:
        return y[neighbour]
    wire = next(w for w in wires if point in w.waypoints)
    c = wire.connection
    if c.source.block == neighbour:
        return _level(neighbour, c.source.port, "out", y, boxes)
    return _level(neighbour, c.target.port, "in", y, boxes)


def _gap(upper: float, lower: float) -> float:
    """The vertical gap under a box or waypoint of height ``upper`` above one of ``lower``."""
    if upper and lower:
        return BOX_GAP
    return 0.2 if upper or lower else 0.12


def _pack(column: list[str], wanted: list[float], heights: dict[str, float],
          y: dict[str, float]) -> None:
    """Set the tops of ``column`` as near ``wanted`` as the order and gaps allow: pushed
    down from the top, pushed up from the bottom, the mean of the two, then overlaps
    pushed down again."""
    h = [heights[n] for n in column]
    down, up = list(wanted), list(wanted)
    for i in range(1, len(column)):
        down[i] = max(down[i], down[i - 1] + h[i - 1] + _gap(h[i - 1], h[i]))
    for i in range(len(column) - 2, -1, -1):
        up[i] = min(up[i], up[i + 1] - h[i] - _gap(h[i], h[i + 1]))
    tops = [(a + b) / 2 for a, b in zip(down, up)]
    for i in range(1, len(column)):
        tops[i] = max(tops[i], tops[i - 1] + h[i - 1] + _gap(h[i - 1], h[i]))
    for node, top in zip(column, tops):
        y[node] = top
