"""The tree-depth bound of the stages after the parser (E2014, ``parser.MAX_TREE_DEPTH``):
the first node of a syntax tree deeper than a limit, found without recursion.

Input: an ``ast`` tree and a limit; output: the node (in source order) or None.
"""

from __future__ import annotations

from . import ast as A


def first_too_deep(root: A.Node, limit: int, pruned: bool = False) -> A.Node | None:
    """The first node (in source order) more than ``limit`` levels below ``root``, found
    without recursion; None when the tree is at most ``limit`` deep. (Node fields hold a
    node, a list of nodes or plain data: ``ast`` has no lists of lists.)

    ``pruned``: the subtrees too short to hold such a node are not walked (most of a
    parsed tree). The tokens below a node lie in its span, and each level down holds
    fewer of them (a node has a token of its own or two children), so below a node of
    span length L at depth d no node is deeper than d + L - 1 (8 more as a margin)."""
    node_type, fields_of, known = A.Node, A.node_fields, A.field_cache()
    stack: list[tuple[A.Node, int]] = [(root, 0)]
    push, pop = stack.append, stack.pop
    while stack:
        node, depth = pop()
        if depth > limit:
            return node
        if pruned:
            span = node.span
            if span is not None and depth + (span.end - span.start) + 8 <= limit:
                continue
        depth += 1
        names = known.get(type(node))
        for name in reversed(names if names is not None else fields_of(type(node))):
            kid = getattr(node, name)
            if isinstance(kid, node_type):
                push((kid, depth))
            elif isinstance(kid, list):
                for item in reversed(kid):
                    if isinstance(item, node_type):
                        push((item, depth))
    return None
