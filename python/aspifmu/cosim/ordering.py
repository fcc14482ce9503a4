"""The Gauss-Seidel order: pure graph code over instance names and connection costs.

A connection A.y -> B.u puts A before B (B then reads y after A has stepped). Where the
connections form a loop (a strongly connected set of instances) some connection must be
read one step late ("cut"): its consumer, stepping first, reads the source's value at t_k.
The master picks, among all orders of the loop's instances, the one whose cut connections
cost least, where cutting a connection from

* a continuous output without direct feedthrough (ModelStructure lists no input among its
  dependencies) costs 1: it is a sample of a state at t_k, e.g. a plant's measured x --
  reading x(t_k) for the step [t_k, t_k+1) is ordinary sample-and-hold;
* a discrete output without direct feedthrough costs 10: a command held over the next step
  would be applied one step late;
* an output with direct feedthrough (or without declared dependencies, which FMI reads as
  "depends on every input") costs 100: an algebraic loop is broken.

Among equally cheap orders, instances fed by external inputs (``set_input``: the loop's
reference, i.e. the controller) come first, then the order of ``add``. In the paper's loop
the plant's x (continuous, no feedthrough) and the controller's v are both cheap to cut, and
the controller, fed with the reference xd, goes first: its command computed from x(t_k)
drives the plant over [t_k, t_k+1) without an extra sample of delay. Instances outside loops
follow the connections (ties: external inputs first, then add order); loops of more than 8
instances are ordered greedily. ``simulate(order=[...])`` overrides the rule;
``System.order()`` shows it.
"""

from __future__ import annotations

import itertools

__all__ = ["order_nodes", "strongly_connected_components"]


def strongly_connected_components(nodes, succ):
    """Strongly connected components (Tarjan), each as a list of nodes."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    for v in nodes:
        if v not in index:
            visit(v)
    return out


def order_nodes(nodes, key, cost, brute_force_max=8):
    """Order nodes so that edge (a, b) puts a before b where possible; inside a loop
    (strongly connected component) choose the order whose backward ("cut") edges cost
    least, ties broken by comparing the members' keys position by position."""
    succ = {}
    for a, b in cost:
        succ.setdefault(a, []).append(b)
    comps = strongly_connected_components(nodes, succ)
    comp_of = {n: i for i, c in enumerate(comps) for n in c}
    # order inside each component
    inner = []
    for comp in comps:
        if len(comp) == 1:
            inner.append(comp)
            continue
        members = set(comp)
        edges = {e: c for e, c in cost.items() if e[0] in members and e[1] in members}
        if len(comp) <= brute_force_max:
            def score(perm, edges=edges):
                pos = {n: i for i, n in enumerate(perm)}
                back = sum(c for (a, b), c in edges.items() if pos[a] > pos[b])
                return (back, [key[n] for n in perm])
            inner.append(list(min(itertools.permutations(sorted(comp, key=key.get)),
                                  key=score)))
        else:  # greedy: next the node whose still-unplaced feeders cost least to cut
            left, perm = set(comp), []
            while left:
                n = min(left, key=lambda m: (sum(c for (a, b), c in edges.items()
                                                 if b == m and a in left and a != m), key[m]))
                perm.append(n)
                left.discard(n)
            inner.append(perm)
    # components in topological order (Kahn), ties by their best key
    dag = {(comp_of[a], comp_of[b]) for a, b in cost if comp_of[a] != comp_of[b]}
    indeg = {i: 0 for i in range(len(comps))}
    for _, j in dag:
        indeg[j] += 1
    ckey = {i: min(key[n] for n in comps[i]) for i in range(len(comps))}
    ready = sorted((i for i in indeg if indeg[i] == 0), key=ckey.get)
    out = []
    while ready:
        i = ready.pop(0)
        out += inner[i]
        for a, b in sorted(dag):
            if a == i:
                indeg[b] -= 1
                if indeg[b] == 0:
                    ready.append(b)
                    ready.sort(key=ckey.get)
    return out
