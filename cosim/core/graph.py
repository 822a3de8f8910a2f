"""The dependency graph of a diagram: evaluation order and algebraic loops.

Nodes are output ports ``(block, port)``. There is an edge from a source output to each
output of the target block that the target input feeds through to (feedthrough is
declared per output). A topological order of this graph is the order in which outputs
are evaluated at a communication point; a cycle is an algebraic loop.
"""
from __future__ import annotations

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
        f"algebraic loop through blocks {', '.join(blocks)}: " + ", ".join(steps))


def evaluation_order(blocks: Mapping[str, Block], graph: nx.DiGraph) -> list[str]:
    """Block names in the order their outputs are evaluated at each communication point.

    Blocks are ordered as a whole where that is possible (ties broken by their order in
    the diagram). Where per-output feedthrough makes that impossible (a state output is
    needed before the block's fed-through inputs are known), the block is evaluated once
    for each run of its outputs in the port order, and so appears more than once.
    """
    import networkx as nx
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
