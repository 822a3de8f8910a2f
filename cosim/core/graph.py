"""The dependency graph of a diagram: evaluation order and algebraic loops.

Nodes are output ports ``(block, port)``. There is an edge from a source output to each
output of the target block that the target input feeds through to (feedthrough is
declared per output). A topological order of this graph is the order in which outputs
are evaluated at a communication point; a cycle is an algebraic loop.

With ``simulation.algebraic_loops: solve`` each strongly connected component of the graph
that is a cycle becomes a loop group (``loop_groups``), solved as one unit by the master
(``cosim.solvers.algebraic``); ``evaluation_order`` then orders the groups as single nodes
(the condensation of the graph).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Sequence

from cosim.core.block import Block
from cosim.core.errors import AlgebraicLoopError

if TYPE_CHECKING:                # networkx is imported where a diagram is checked, not with cosim
    import networkx as nx


def dependency_graph(blocks: Mapping[str, Block], connections: Sequence) -> nx.DiGraph:
    """Graph of fed-through dependencies between output ports (and port-less blocks)."""
    import networkx as nx
    graph = nx.DiGraph()
    for name, block in blocks.items():
        if not block.output_ports:
            graph.add_node((name, None))
        for port in block.output_ports:
            graph.add_node((name, port.name))
    for connection in connections:
        source = (connection.source.block, connection.source.port)
        target = blocks[connection.target.block]
        dependents = [out for out, deps in target.feedthrough.items()
                      if connection.target.port in deps]
        for out in dependents:
            graph.add_edge(source, (connection.target.block, out), via=connection.target.port)
    return graph


def check_no_algebraic_loop(graph: nx.DiGraph) -> None:
    """Raise AlgebraicLoopError naming the ports of a cycle, if there is one."""
    import networkx as nx
    try:
        cycle = nx.find_cycle(graph)
    except nx.NetworkXNoCycle:
        return
    steps = [f"{a[0]}.{a[1]} -> {b[0]}.{graph.edges[a, b]['via']}" for a, b in cycle]
    blocks = sorted({a[0] for a, _ in cycle})
    raise AlgebraicLoopError(
        f"algebraic loop through blocks {', '.join(blocks)}: " + ", ".join(steps)
        + " (set simulation.algebraic_loops: solve to solve it by Newton iteration)")


@dataclass(frozen=True)
class LoopGroup:
    """One algebraic loop as the master solves it: the output ports on the cycle(s) (its
    unknowns) and the blocks they belong to, in diagram order."""

    blocks: tuple[str, ...]
    ports: tuple[tuple[str, str], ...]

    def __str__(self) -> str:
        return (f"loop through blocks {', '.join(self.blocks)} "
                f"({', '.join(f'{b}.{p}' for b, p in self.ports)})")


def loop_groups(blocks: Mapping[str, Block], graph: nx.DiGraph) -> list[LoopGroup]:
    """The strongly connected components of ``graph`` that contain a cycle, as loop groups
    (ports and blocks in diagram order)."""
    import networkx as nx
    position = {name: i for i, name in enumerate(blocks)}
    port_position = {(name, port.name): (position[name], j)
                     for name, block in blocks.items()
                     for j, port in enumerate(block.output_ports)}
    groups = []
    for component in nx.strongly_connected_components(graph):
        node = next(iter(component))
        if len(component) == 1 and not graph.has_edge(node, node):
            continue
        ports = sorted(component, key=port_position.get)
        names = tuple(dict.fromkeys(b for b, _ in ports))
        groups.append(LoopGroup(tuple(sorted(names, key=position.get)), tuple(ports)))
    return sorted(groups, key=lambda g: port_position[g.ports[0]])


def evaluation_order(blocks: Mapping[str, Block], graph: nx.DiGraph,
                     groups: Sequence[LoopGroup] = ()) -> list[str | LoopGroup]:
    """Block names in the order their outputs are evaluated at each communication point.

    Blocks are ordered as a whole where that is possible (ties broken by their order in
    the diagram). Where per-output feedthrough makes that impossible (a state output is
    needed before the block's fed-through inputs are known), the block is evaluated once
    for each run of its outputs in the port order, and so appears more than once. With
    loop ``groups``, each group is one entry of the order, where it is solved.
    """
    import networkx as nx
    if groups:
        return _order_with_groups(blocks, graph, groups)
    position = {name: i for i, name in enumerate(blocks)}
    block_graph = nx.DiGraph()
    block_graph.add_nodes_from(blocks)
    block_graph.add_edges_from((a[0], b[0]) for a, b in graph.edges() if a[0] != b[0])
    if nx.is_directed_acyclic_graph(block_graph):
        return list(nx.lexicographical_topological_sort(block_graph, key=position.get))
    order = nx.lexicographical_topological_sort(
        graph, key=lambda node: (position[node[0]], str(node[1])))
    schedule: list[str] = []
    for block, _ in order:
        if not schedule or schedule[-1] != block:
            schedule.append(block)
    return schedule


def _order_with_groups(blocks: Mapping[str, Block], graph: nx.DiGraph,
                       groups: Sequence[LoopGroup]) -> list[str | LoopGroup]:
    """The order of the condensed graph (each group one node), as block runs and groups.

    Consecutive ports of one block are one run of that block, as without groups; a block
    that is also in a group is evaluated again by the group."""
    import networkx as nx
    position = {name: i for i, name in enumerate(blocks)}
    group_of = {port: k for k, group in enumerate(groups) for port in group.ports}
    condensed = nx.DiGraph()
    node_of = {node: ("group", group_of[node]) if node in group_of else ("port", node)
               for node in graph.nodes}
    condensed.add_nodes_from(node_of.values())
    condensed.add_edges_from((node_of[a], node_of[b]) for a, b in graph.edges()
                             if node_of[a] != node_of[b])

    def key(node):
        kind, value = node
        first = groups[value].ports[0] if kind == "group" else value
        return (position[first[0]], str(first[1]))

    order: list[str | LoopGroup] = []
    for kind, value in nx.lexicographical_topological_sort(condensed, key=key):
        if kind == "group":
            order.append(groups[value])
        elif not order or order[-1] != value[0]:
            order.append(value[0])
    return order
