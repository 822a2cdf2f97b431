"""Geometry of the sphere-sleeper contacts: steps 1-3 of dem.contact.sleeper's numbered
procedure, for one candidate sphere (centre x, reach R + r) at a time.

1. :func:`closest_features`: the closest point of every candidate facet and its feature;
2. :func:`local_minima`: keep a feature only where it is a local minimum of the distance;
3. :func:`merge_minima`: deepest first, near-parallel normals merged into one contact.

Pure geometry: no contact history, no law. Results go to the candidate's rows of the
scratch arrays of a SleeperContacts record (``s_*``) and to ``c_normal``.
"""

import math

from .._jit import jit
from ..triangle import closest_on_triangle

MAXC = 4  # contacts per (sphere, sleeper)
MAXF = 24  # overlapping facets examined per sphere (overflow is flagged)

# feature keys: type + 4 * id
F_FACE, F_EDGE, F_NODE = 0, 1, 2


@jit
def _inward_normal(pos, node_body, facets, f):
    """Minus the unit normal of facet f (counter-clockwise seen from outside)."""
    a = node_body[facets[f, 0]]
    b = node_body[facets[f, 1]]
    c = node_body[facets[f, 2]]
    u0, u1, u2 = pos[b, 0] - pos[a, 0], pos[b, 1] - pos[a, 1], pos[b, 2] - pos[a, 2]
    v0, v1, v2 = pos[c, 0] - pos[a, 0], pos[c, 1] - pos[a, 1], pos[c, 2] - pos[a, 2]
    n0 = u1 * v2 - u2 * v1
    n1 = u2 * v0 - u0 * v2
    n2 = u0 * v1 - u1 * v0
    s = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    return -n0 / s, -n1 / s, -n2 / s


@jit
def _has(table, f, v):
    """v is one of table[f, 0:3] (a facet's links or nodes)."""
    return table[f, 0] == v or table[f, 1] == v or table[f, 2] == v


@jit
def closest_features(lo, hi, cand_sphere, s_pos, s_radius, R, cand_start, cand_facet, facets, node_body, facet_links,
                     links, pos, overflow, s_key, s_facet, s_d, s_p, s_w, s_nodes, m_of):  # fmt: skip
    """Step 1, for candidates lo .. hi-1: the closest point of each candidate facet to the
    sphere's centre x, with its feature (face, edge in the edge's own parametrisation, or
    node), weights and nodes, for those nearer than R + r; m_of[ci - lo] = how many (at most
    MAXF, overflow counted).

    A block of candidates per call, and only the SleeperContacts fields it uses: numba increfs
    and decrefs every array that crosses a call (inlined or not), and a call per candidate
    with the whole record cost more than its geometry (docs/benchmarks.md). Fused on purpose:
    the face, edge and node cases of one facet share the projections computed first.
    """
    for ci in range(lo, hi):
        sphere = cand_sphere[ci]
        x0, x1, x2 = s_pos[sphere, 0], s_pos[sphere, 1], s_pos[sphere, 2]
        reach = R + s_radius[sphere]
        m = 0
        for q in range(cand_start[ci], cand_start[ci + 1]):
            f = cand_facet[q]
            na = facets[f, 0]
            nb = facets[f, 1]
            nc = facets[f, 2]
            ba = node_body[na]
            bb = node_body[nb]
            bc = node_body[nc]
            region, wa, wb, wc = closest_on_triangle(
                x0,
                x1,
                x2,
                pos[ba, 0],
                pos[ba, 1],
                pos[ba, 2],
                pos[bb, 0],
                pos[bb, 1],
                pos[bb, 2],
                pos[bc, 0],
                pos[bc, 1],
                pos[bc, 2],
            )
            p0 = wa * pos[ba, 0] + wb * pos[bb, 0] + wc * pos[bc, 0]
            p1 = wa * pos[ba, 1] + wb * pos[bb, 1] + wc * pos[bc, 1]
            p2 = wa * pos[ba, 2] + wb * pos[bb, 2] + wc * pos[bc, 2]
            e0, e1, e2 = p0 - x0, p1 - x1, p2 - x2
            d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            if d >= reach:
                continue
            if m >= MAXF:
                overflow[0] += 1
                break
            id0, id1, id2 = na, nb, nc
            if region == 0:
                key = F_FACE + 4 * f
            elif region <= 3:
                e = region - 1
                lk = facet_links[f, e]
                key = F_EDGE + 4 * lk
                # the edge's own parametrisation: weights independent of the facet that found it
                i = links[lk, 0]
                j = links[lk, 1]
                bi = node_body[i]
                bj = node_body[j]
                g0 = pos[bj, 0] - pos[bi, 0]
                g1 = pos[bj, 1] - pos[bi, 1]
                g2 = pos[bj, 2] - pos[bi, 2]
                t = ((x0 - pos[bi, 0]) * g0 + (x1 - pos[bi, 1]) * g1 + (x2 - pos[bi, 2]) * g2) / (
                    g0 * g0 + g1 * g1 + g2 * g2
                )
                t = min(max(t, 0.0), 1.0)
                id0, id1, id2 = i, j, -1
                wa, wb, wc = 1.0 - t, t, 0.0
                p0 = pos[bi, 0] + t * g0
                p1 = pos[bi, 1] + t * g1
                p2 = pos[bi, 2] + t * g2
                e0, e1, e2 = p0 - x0, p1 - x1, p2 - x2
                d = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
            else:
                k = facets[f, region - 4]
                key = F_NODE + 4 * k
                bk = node_body[k]
                id0, id1, id2 = k, -1, -1
                wa, wb, wc = 1.0, 0.0, 0.0
                p0, p1, p2 = pos[bk, 0], pos[bk, 1], pos[bk, 2]
            s_key[ci, m] = key
            s_facet[ci, m] = f
            s_d[ci, m] = d
            s_p[ci, m, 0] = p0
            s_p[ci, m, 1] = p1
            s_p[ci, m, 2] = p2
            s_w[ci, m, 0] = wa
            s_w[ci, m, 1] = wb
            s_w[ci, m, 2] = wc
            s_nodes[ci, m, 0] = id0
            s_nodes[ci, m, 1] = id1
            s_nodes[ci, m, 2] = id2
            m += 1
        m_of[ci - lo] = m


@jit
def local_minima(lo, hi, m_of, s_key, s_facet, s_keep, facet_links, facets):
    """Step 2, for candidates lo .. hi-1: s_keep[ci, a] = 1 for the first entry of each
    feature that is a local minimum over the mesh (every facet holding that edge or node
    reported it), else 0."""
    for ci in range(lo, hi):
        m = m_of[ci - lo]
        # local minima, one entry per feature (the first with its key)
        for a in range(m):
            key = s_key[ci, a]
            keep = 1
            for b in range(a):
                if s_key[ci, b] == key:
                    keep = 0
                    break
            if keep and key % 4 != F_FACE:
                fid = key // 4
                for b in range(m):
                    g = s_facet[ci, b]
                    if s_key[ci, b] == key:
                        continue
                    if key % 4 == F_EDGE:
                        inside = _has(facet_links, g, fid)
                    else:
                        inside = _has(facets, g, fid)
                    if inside:
                        keep = 0
                        break
            s_keep[ci, a] = keep


@jit
def merge_minima(lo, hi, m_of, cand_sphere, s_pos, R, cos_merge, pos, node_body, facets, s_keep, s_d, s_key, s_p,
                 s_facet, c_overlap, c_nodes, c_normal, sel_of, nsel_of):  # fmt: skip
    """Step 3, for candidates lo .. hi-1: local minima deepest first (ties by key); one whose
    normal is within theta_merge of an already selected one is merged into it. Writes the
    selected entries to sel_of[ci - lo] and their normals to c_normal[ci]; nsel_of[ci - lo] =
    how many (at most MAXC)."""
    for ci in range(lo, hi):
        sphere = cand_sphere[ci]
        x0, x1, x2 = s_pos[sphere, 0], s_pos[sphere, 1], s_pos[sphere, 2]
        m = m_of[ci - lo]
        sel = sel_of[ci - lo]
        # step 3: deepest first (ties by key), merge near-parallel normals
        for k in range(MAXC):
            c_overlap[ci, k] = 0.0
            c_nodes[ci, k, 0] = -1
        nsel = 0
        while nsel < MAXC:
            best = -1
            for a in range(m):
                if s_keep[ci, a] != 1:
                    continue
                if (
                    best < 0
                    or s_d[ci, a] < s_d[ci, best]
                    or (s_d[ci, a] == s_d[ci, best] and s_key[ci, a] < s_key[ci, best])
                ):
                    best = a
            if best < 0:
                break
            s_keep[ci, best] = 2
            d = s_d[ci, best]
            if d > 1e-12 * R:
                n0 = (s_p[ci, best, 0] - x0) / d
                n1 = (s_p[ci, best, 1] - x1) / d
                n2 = (s_p[ci, best, 2] - x2) / d
            else:
                # centre on the skeleton: push out along the facet's outward normal
                n0, n1, n2 = _inward_normal(pos, node_body, facets, s_facet[ci, best])
            merged = False
            for k in range(nsel):
                if n0 * c_normal[ci, k, 0] + n1 * c_normal[ci, k, 1] + n2 * c_normal[ci, k, 2] > cos_merge:
                    merged = True
                    break
            if merged:
                continue
            sel[nsel] = best
            c_normal[ci, nsel, 0] = n0
            c_normal[ci, nsel, 1] = n1
            c_normal[ci, nsel, 2] = n2
            nsel += 1
        nsel_of[ci - lo] = nsel
