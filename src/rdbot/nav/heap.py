"""A binary min-heap of int64 keys with decrease-key, and the exact cost keys, for the numba kernels."""

from __future__ import annotations

import numpy as np
from numba import njit

# numba caches its callers' machine code with these functions inlined and does not notice edits
# here: after changing this file, delete src/rdbot/nav/__pycache__.

# A key packs floor(f * 2**23) above a 20-bit tie-break; docs/planner.md shows why distinct
# path costs f = a + b·√2 (a, b < 2**20) always get distinct keys in the right order.
_SCALE = float(1 << 23)
_TIE_BITS = 20
_TIE_MAX = (1 << _TIE_BITS) - 1


@njit(cache=True, nogil=True, inline="always")
def cost_key(f, g):
    """Heap key of priority f (smaller first); among equal f, the larger g comes first."""
    tie = min(np.int64(g), _TIE_MAX)
    return (np.int64(f * _SCALE) << _TIE_BITS) | (_TIE_MAX - tie)


@njit(cache=True, nogil=True, inline="always")
def push(keys, nodes, pos, size, key, node):
    """Add `node` (not in the heap) with `key`; returns the new size."""
    _sift_up(keys, nodes, pos, size, key, node)
    return size + 1


@njit(cache=True, nogil=True, inline="always")
def decrease(keys, nodes, pos, key, node):
    """Lower the key of `node`, already in the heap."""
    _sift_up(keys, nodes, pos, pos[node], key, node)


@njit(cache=True, nogil=True, inline="always")
def pop(keys, nodes, pos, size):
    """Remove the smallest entry; returns (its node, the new size). `size` must be > 0."""
    top = nodes[0]
    size -= 1
    if size > 0:
        key, node = keys[size], nodes[size]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= size:
                break
            if child + 1 < size and keys[child + 1] < keys[child]:
                child += 1
            if key <= keys[child]:
                break
            keys[i] = keys[child]
            nodes[i] = nodes[child]
            pos[nodes[i]] = i
            i = child
        keys[i] = key
        nodes[i] = node
        pos[node] = i
    return top, size


@njit(cache=True, nogil=True, inline="always")
def _sift_up(keys, nodes, pos, i, key, node):
    while i > 0:
        up = (i - 1) >> 1
        if keys[up] <= key:
            break
        keys[i] = keys[up]
        nodes[i] = nodes[up]
        pos[nodes[i]] = i
        i = up
    keys[i] = key
    nodes[i] = node
    pos[node] = i
